"""The client's own logic, without a server: how fields are read from the server's messages
(worded as server/core/errors.cpp and engine/cases/case_parser.cpp word them), chunk
assembly, the CSV format, records, and the checks made before anything is sent."""

from __future__ import annotations

import math
import tempfile
import unittest
from pathlib import Path

import grpc
import numpy as np

import basintwin
from basintwin._generated import calibration_pb2, runs_pb2
from basintwin.series import assemble_chunks, series_dict


class FakeRpcError(grpc.RpcError):
    def __init__(self, code, details):
        super().__init__(details)
        self._code, self._details = code, details

    def code(self):
        return self._code

    def details(self):
        return self._details


class FieldOfServerMessages(unittest.TestCase):
    # (message as the server words it, field the client must report)
    CASES = [
        ("wave.tp = -1 is not allowed: 0 < tp <= 30 s", "wave.tp"),
        ("base_specs_json[0]: wave.tp = -1 is not allowed: 0 < tp <= 30 s", "wave.tp"),
        ("spec_json: wave.focus_amplitude = -0.2 is not allowed: > 0 m", "wave.focus_amplitude"),
        ("spec_json: wave.hs is missing: a focused wave needs hs", "wave.hs"),
        ("spec_json: gauges[3] = \"WG99\" is not allowed: a gauge of basin b: WG1, WG2",
         "gauges[3]"),
        ("phases_deg = [0, 90]: allowed [0, 180] (a pair) or [0, 90, 180, 270]", "phases_deg"),
        ("steepness_scales[1] = -1: a steepness scale must be > 0", "steepness_scales[1]"),
        ("channels[1].values[7] = nan: samples must be finite", "channels[1].values[7]"),
        ("channel = 'pitch': run 3 has no such channel; it has surge", "channel"),
        ("steepness_scales, spreading_deg, tp_s = all empty: give at least one list",
         "steepness_scales, spreading_deg, tp_s"),
        ("spec_json: the engine refused the spec: bad", "spec_json"),
        ("no run with id 4242", None),
        ("batch 3 group 0 is incomplete: run 7 (phase 0) is RUNNING", None),
        ("the queue is full: 10 runs are QUEUED and this submission adds 2", None),
        ("", None),
    ]

    def test_field_of(self):
        for message, field in self.CASES:
            with self.subTest(message=message):
                self.assertEqual(basintwin.field_of(message), field)

    def test_every_line_of_a_multi_problem_spec(self):
        message = ("spec_json: wave.tp = -1 is not allowed: 0 < tp <= 30 s\n"
                   "wave.hs = -0.1 is not allowed: hs > 0 m\n"
                   "duration is missing: the record length [s]")
        self.assertEqual(basintwin.field_of(message), "wave.tp")
        self.assertEqual(basintwin.fields_of(message), ["wave.tp", "wave.hs", "duration"])

    def test_from_rpc_error_keeps_status_message_and_field(self):
        error = basintwin.BasinTwinError.from_rpc_error(
            FakeRpcError(grpc.StatusCode.INVALID_ARGUMENT,
                         "base_specs_json[0]: wave.tp = -1 is not allowed: 0 < tp <= 30 s"),
            "127.0.0.1:1", "submitting the pair")
        self.assertEqual(error.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertEqual(error.code_name, "INVALID_ARGUMENT")
        self.assertEqual(error.field, "wave.tp")
        self.assertTrue(error.message.endswith("30 s."))
        self.assertIn("INVALID_ARGUMENT", str(error))

    def test_transport_errors_name_no_field(self):
        error = basintwin.BasinTwinError.from_rpc_error(
            FakeRpcError(grpc.StatusCode.UNAVAILABLE,
                         "failed to connect to all addresses; last error: UNKNOWN: "
                         "ipv4:127.0.0.1:1: Failed to connect to remote host: Connection refused"),
            "127.0.0.1:1", "listing runs")
        self.assertIsNone(error.field)
        self.assertEqual(error.message, "no BasinTwin server is answering at 127.0.0.1:1 (start "
                         "one with `basintwin-server serve`, or pass server= or set "
                         "BASINTWIN_SERVER).")
        error = basintwin.BasinTwinError.from_rpc_error(
            FakeRpcError(grpc.StatusCode.INTERNAL, "store: disk I/O error"), "h:1", "reading run 3")
        self.assertIsNone(error.field)
        self.assertEqual(error.message, "the server failed while reading run 3: store: disk I/O "
                         "error.")


def chunk(channel, first, values, total, start=0.0, dt=0.1, last=False):
    return runs_pb2.SeriesChunk(channel=channel, start_time_s=start, dt_s=dt, first_index=first,
                                values=values, total_samples=total, last=last)


class ChunkAssembly(unittest.TestCase):
    def test_channels_in_order(self):
        series = assemble_chunks([
            chunk("a", 0, [1.0, 2.0], 5), chunk("a", 2, [3.0, 4.0, 5.0], 5, last=True),
            chunk("b", 0, [9.0], 1, start=1.0, dt=0.5, last=True)])
        self.assertEqual([s.name for s in series], ["a", "b"])
        np.testing.assert_array_equal(series[0].values, [1, 2, 3, 4, 5])
        np.testing.assert_array_equal(series[0].time, [0.0, 0.1, 0.2, 0.30000000000000004, 0.4])
        self.assertEqual((series[1].start_time_s, series[1].dt_s), (1.0, 0.5))

    def test_out_of_order_gap_and_short_channels_are_refused(self):
        bad = {
            "starting at sample 2": [chunk("a", 2, [1.0], 3)],
            "out of order": [chunk("a", 0, [1.0], 3), chunk("a", 2, [1.0], 3)],
            "after 1 of 3": [chunk("a", 0, [1.0], 3), chunk("b", 0, [1.0], 1)],
        }
        for words, chunks in bad.items():
            with self.subTest(words):
                with self.assertRaises(basintwin.BasinTwinError) as caught:
                    assemble_chunks(chunks)
                self.assertEqual(caught.exception.code, grpc.StatusCode.DATA_LOSS)
                self.assertIn(words, caught.exception.message)

    def test_dict_needs_one_grid(self):
        a = basintwin.Series("a", 0.0, 0.1, np.zeros(3))
        b = basintwin.Series("b", 0.05, 0.1, np.zeros(3))
        self.assertEqual(list(series_dict([a])), ["time", "a"])
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            series_dict([a, b])
        self.assertEqual(caught.exception.field, "channels")
        self.assertIn("a (start 0.0 s", caught.exception.message)


class Csv(unittest.TestCase):
    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="basintwin-pytest-csv-"))

    def write(self, text):
        path = self.dir / "f.csv"
        path.write_text(text)
        return path

    def test_round_trip_is_exact(self):
        awkward = np.array([0.1 + 0.2, 1e-300, -0.0, 5e-324, 1.7976931348623157e308, -2.5])
        data = {"time": np.arange(6) * 0.005, "eta.WG9": awkward, "surge": awkward[::-1].copy()}
        path = self.dir / "r.csv"
        basintwin.write_csv(path, data)
        self.assertEqual(path.read_text().splitlines()[0], "time,eta.WG9,surge")
        back = basintwin.read_csv(path)
        self.assertEqual(list(back), ["time", "eta.WG9", "surge"])
        for name in data:
            np.testing.assert_array_equal(back[name], data[name])
        self.assertEqual(np.signbit(back["eta.WG9"][2]), True)

    def test_errors_name_line_and_column(self):
        cases = {
            "x,surge\n0,1\n1,2\n": ("line 1", "x"),
            "time\n0\n1\n": ("no channel", "time"),
            "time,surge\n0,1\n0.1,abc\n": ("line 3: column surge = \"abc\"", "surge"),
            "time,surge\n0,1\n0.1,nan\n": ("must be a finite number", "surge"),
            "time,surge\n0,1\n0.1\n": ("1 cells where the header has 2", "columns"),
            "time,surge\n0,1\n": ("at least two rows", "time"),
            "time,surge\n0,1\n0.1,2\n0.3,3\n": ("not uniformly sampled", "time"),
            "time,surge,surge\n0,1,1\n1,2,2\n": ("appears twice", "surge"),
            "": ("empty", "time"),
        }
        for text, (words, field) in cases.items():
            with self.subTest(text=text):
                with self.assertRaises(basintwin.BasinTwinError) as caught:
                    basintwin.read_csv(self.write(text))
                self.assertIn(words, caught.exception.message)
                self.assertEqual(caught.exception.field, field)
                self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)

    def test_missing_file(self):
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            basintwin.read_csv(self.dir / "nope.csv")
        self.assertEqual(caught.exception.field, "path")

    def test_dataframe(self):
        frame = basintwin.to_dataframe({"time": np.array([0.0, 0.5]),
                                        "surge": np.array([1.0, 2.0])})
        self.assertEqual(frame.index.name, "time")
        self.assertEqual(list(frame.columns), ["surge"])
        self.assertEqual(frame.loc[0.5, "surge"], 2.0)


class Records(unittest.TestCase):
    def test_enums_are_lowercase_words_and_json_is_parsed(self):
        run = basintwin.Run.from_proto(runs_pb2.Run(
            id=3, batch_id=2, state=runs_pb2.RUN_STATE_SUCCEEDED,
            source=runs_pb2.RUN_SOURCE_MEASURED,
            spec_json='{"name":"x","units":{"surge":"m"}}'))
        self.assertEqual((run.state, run.source, run.spec["units"]), ("succeeded", "measured",
                                                                      {"surge": "m"}))
        self.assertTrue(run.done)
        leased = basintwin.Run.from_proto(runs_pb2.Run(
            id=4, attempts=2, worker="node7 pid 4242", executor_job="1234"))
        self.assertEqual((leased.attempts, leased.worker, leased.executor_job),
                         (2, "node7 pid 4242", "1234"))
        self.assertEqual((run.attempts, run.worker, run.executor_job), (0, "", ""))
        batch = basintwin.Batch.from_proto(runs_pb2.Batch(
            id=2, kind=runs_pb2.BATCH_KIND_FOUR_PHASE, state=runs_pb2.RUN_STATE_RUNNING,
            phases_deg=[0, 90, 180, 270], run_ids=[3, 4, 5, 6]))
        self.assertEqual((batch.kind, batch.state, batch.done), ("four_phase", "running", False))
        self.assertNotIn("request", repr(batch))
        decomposition = basintwin.Decomposition.from_proto(runs_pb2.Decomposition(
            state=runs_pb2.DECOMPOSITION_STATE_PENDING, summary_json=""))
        self.assertEqual((decomposition.state, decomposition.summary), ("pending", {}))

    def test_the_summary_dict_has_the_stored_shape(self):
        # runs.proto DecompositionSummary as the stored summary's dict: parts by name, None
        # for a part with no peak, for NaN and for an absent ratio.
        summary = runs_pb2.DecompositionSummary(dt_s=0.005, samples=12001)
        summary.filter.cutoff_hz = math.nan
        surge = summary.channels.add(channel="surge", unit="m", complete=True, baseline=0.3)
        surge.parts.add(part="odd", valid=True, peak=0.08, time_s=30.0, ratio_to_odd=1.0)
        surge.parts.add(part="even", valid=True, peak=0.01, reference=0.3)
        surge.parts.add(part="even_sub", valid=False)
        surge.free_superharmonic_packet.group_time_s = 30.0
        d = basintwin.Decomposition.from_proto(runs_pb2.Decomposition(
            state=runs_pb2.DECOMPOSITION_STATE_SUCCEEDED, summary=summary,
            summary_json='{"ignored": true}'))
        self.assertEqual(d.summary["samples"], 12001)
        self.assertIsNone(d.summary["filter"]["cutoff_hz"])
        parts = d.summary["channels"][0]["parts"]
        self.assertEqual(list(parts), ["odd", "even", "even_sub"])
        self.assertEqual(parts["odd"]["ratio_to_odd"], 1.0)
        self.assertIsNone(parts["even"]["ratio_to_odd"])
        self.assertEqual(parts["even"]["reference"], 0.3)
        self.assertIsNone(parts["even_sub"])
        packet = d.summary["channels"][0]["free_superharmonic_packet"]
        self.assertEqual((packet["found"], packet["arrival_time_s"], packet["group_time_s"]),
                         (False, None, 30.0))
        self.assertNotIn("message", d.summary["channels"][0])
        # A server without a typed summary (an older one, or a test analyzer's own shape).
        old = basintwin.Decomposition.from_proto(runs_pb2.Decomposition(
            state=runs_pb2.DECOMPOSITION_STATE_SUCCEEDED, summary_json='{"eta": {"odd_peak": 1}}'))
        self.assertEqual(old.summary, {"eta": {"odd_peak": 1}})

    def test_units_follow_the_design_names(self):
        expected = {"eta.WG9": "m", "paddle.stroke": "m", "surge.odd": "m", "heave": "m",
                    "pitch.even_sub": "deg", "yaw": "deg", "tension.ML3": "N", "force.Fz": "N",
                    "force.My": "N m", "temperature": ""}
        self.assertEqual({n: basintwin.unit_of(n) for n in expected}, expected)


class Calibrations(unittest.TestCase):
    def test_the_record_and_its_progress(self):
        message = calibration_pb2.Calibration(
            id=7, name="fit", label="l", state=runs_pb2.RUN_STATE_RUNNING, attempts=1,
            base_floater="tetrasub-1to40", calibrated_floater="tetrasub-1to40-cal",
            progress=calibration_pb2.CalibrationProgress(
                stage="iterating", iteration=2, max_iterations=50, cost=0.5, initial_cost=8.0,
                engine_runs=9, engine_runs_per_iteration=3, engine_runs_planned=156))
        c = basintwin.Calibration.from_proto(message)
        self.assertEqual((c.state, c.done, c.progress.stage, c.progress.iteration),
                         ("running", False, "iterating", 2))
        self.assertEqual(c.progress.fraction, 9 / 156)
        # Without details nothing is parsed into the JSON fields.
        self.assertEqual((c.spec, c.result, c.history, c.floater, c.curves),
                         (None, None, None, None, None))
        detailed = basintwin.Calibration.from_proto(calibration_pb2.Calibration(
            id=7, state=runs_pb2.RUN_STATE_SUCCEEDED, spec_json='{"name":"fit"}',
            result_json='{"termination":"CONVERGENCE"}', history_json='[{"iteration":0}]',
            floater_json='{"id":"x"}', curves_json='[]'))
        self.assertTrue(detailed.done)
        self.assertEqual((detailed.spec, detailed.result["termination"], detailed.history,
                          detailed.floater), ({"name": "fit"}, "CONVERGENCE",
                                              [{"iteration": 0}], {"id": "x"}))
        queued = basintwin.Calibration.from_proto(calibration_pb2.Calibration(id=8))
        self.assertEqual((queued.state, queued.progress.fraction), ("unspecified", 0.0))

    def test_csv_records_are_inlined_at_any_depth(self):
        folder = Path(tempfile.mkdtemp(prefix="basintwin-pytest-inline-"))
        (folder / "crest.csv").write_text("time,heave\n0,0.1\n")
        (folder / "sub").mkdir()
        (folder / "sub" / "trough.csv").write_text("time,heave\n0,-0.1\n")
        absolute = folder / "abs.csv"
        absolute.write_text("time,heave\n0,0\n")
        spec = {"targets": [
            {"measured": {"crest": {"csv": "crest.csv"}, "trough": {"csv": "sub/trough.csv"}}},
            {"measured": {"csv": str(absolute)}},
            {"measured": {"simulate": "tetrasub-1to40"}}]}
        basintwin.inline_csv_records(spec, folder)
        self.assertEqual(spec["targets"][0]["measured"],
                         {"crest": {"csv_text": "time,heave\n0,0.1\n"},
                          "trough": {"csv_text": "time,heave\n0,-0.1\n"}})
        self.assertEqual(spec["targets"][1]["measured"], {"csv_text": "time,heave\n0,0\n"})
        self.assertEqual(spec["targets"][2]["measured"], {"simulate": "tetrasub-1to40"})
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            basintwin.inline_csv_records(
                {"targets": [{}, {"measured": {"trough": {"csv": "gone.csv"}}}]}, folder)
        self.assertEqual(caught.exception.field, "targets[1].measured.trough.csv")
        self.assertIn("gone.csv", caught.exception.message)


class ClientArguments(unittest.TestCase):
    """Checks made before any connection (a Client connects lazily)."""

    def test_constructor_checks(self):
        pem = Path(tempfile.mkdtemp(prefix="basintwin-pytest-pem-")) / "ca.txt"
        pem.write_text("not a certificate\n")
        cases = [
            (dict(server="localhost"), "server"),
            (dict(server="127.0.0.1:port"), "server"),
            (dict(timeout=0), "timeout"),
            (dict(tls_ca=pem), "tls_ca"),
            (dict(tls_ca=pem.parent / "missing.pem"), "tls_ca"),
        ]
        for kwargs, field in cases:
            with self.subTest(kwargs=kwargs):
                with self.assertRaises(basintwin.BasinTwinError) as caught:
                    basintwin.Client(**kwargs)
                self.assertEqual(caught.exception.field, field)

    def test_arguments_checked_before_sending(self):
        with basintwin.Client("127.0.0.1:1") as client:
            cases = [
                (lambda: client.submit_batch([]), "cases"),
                (lambda: client.submit_batch("F11"), "cases"),
                (lambda: client.submit_run(42), "case"),
                (lambda: client.submit_sweep({"name": "x"}, steepness="ab"), "steepness"),
                (lambda: client.wait(run=1, batch=2), "target"),
                (lambda: client.batches(kind="triple"), "kind"),
                (lambda: client.series(1, decimation=1.5), "decimation"),
                (lambda: client.series(True), "run"),
                (lambda: client.spectra(1, max_frequency_hz=-1), "max_frequency_hz"),
                (lambda: client.decomposition_spectra(1, max_frequency_hz=float("nan")),
                 "max_frequency_hz"),
                (lambda: client.upload({"time": [0, 1]}, 0, "x"), "data"),
                (lambda: client.upload({"surge": [1, 2]}, 0, ""), "label"),
                (lambda: client.upload({"surge": [1, 2]}, 360, "x"), "phase_deg"),
                (lambda: client.upload({"surge": [1, 2], "heave": [1]}, 0, "x", dt_s=1), "data"),
                (lambda: client.upload({"surge": [1, 2]}, 0, "x", dt_s=-1), "dt_s"),
                (lambda: client.upload({"surge": [1, 2]}, 0, "x", dt_s=1, kind="sweep"), "kind"),
                (lambda: client.calibrate("spar-cal.json"), "spec"),
                (lambda: client.calibrate(Path("/no/such/spec.json")), "spec"),
                (lambda: client.calibration(0), "calibration"),
                (lambda: client.calibrations(state="done"), "state"),
                (lambda: client.calibrations(limit=0), "limit"),
                (lambda: client.cancel(calibration=1, run=2), "target"),
                (lambda: client.wait(calibration=-3), "calibration"),
            ]
            for call, field in cases:
                with self.subTest(field=field):
                    with self.assertRaises(basintwin.BasinTwinError) as caught:
                        call()
                    self.assertEqual(caught.exception.field, field)
                    self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)


if __name__ == "__main__":
    unittest.main()
