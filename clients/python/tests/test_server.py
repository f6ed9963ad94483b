"""The Python client against the real basintwin-server on loopback (issue 12's tests).

References, independent of the client:
- the C++ CLI's CSV export of the same runs (``basintwin series`` / ``decomposition
  --out``), which writes every value in the shortest text that reads back to the same
  double (docs/cli.md): parsed with the csv module, it must equal what the client
  returns bit for bit, so the comparison is exact;
- the FNV-1a 64 checksums the server stores per channel (docs/server.md), recomputed here
  from the downloaded float64 samples;
- the definition of the two-phase separation (docs/analysis.md): odd = (X_0 - X_180)/2,
  even = (X_0 + X_180)/2, even = even_sub + even_super.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import socket
import shutil
import subprocess
import tempfile
import threading
import time
import unittest
from pathlib import Path

import grpc
import numpy as np

import basintwin
from server_process import ServerProcess, artifacts_dir, bin_dir, run_cli

# (X_0 - X_180)/2 computed here and by the server's analysis differ by rounding only: the
# server computes the same two operations in double precision, so the parts agree to a
# few ulps of the members' magnitude.
SEPARATION_RTOL = 1e-12
# even_sub and even_super come from a complementary spectral split of even (FFT, filter,
# inverse FFT); their sum returns even to FFT round-off, ~1e-15 of the record's peak.
SPLIT_RTOL = 1e-10
# Comparison metrics of runs on one grid are sums over the same samples, computed here with
# numpy in another order: they agree to round-off of sums of ~1000 terms.
COMPARE_RTOL = 1e-12
# The server refines the cross-correlation peak between samples; the true lag below is a
# whole number of samples, so a correct refinement lands far within a tenth of a step.
LAG_TOLERANCE_STEPS = 0.1
# The server's spectra (engine/analysis's own FFT) against numpy's pocketfft of the same
# samples: two FFTs of 12001 points differ by round-off, ~1e-14 of the largest amplitude.
SPECTRUM_RTOL = 1e-10


def reference_spectrum(x: np.ndarray) -> np.ndarray:
    """One-sided amplitude spectrum with numpy (docs/analysis.md's definition, rectangular
    window): |X_k| 2/n, the mean (k = 0) and the Nyquist bin (even n) as themselves."""
    n = len(x)
    amplitude = np.abs(np.fft.rfft(x)) * 2.0 / n
    amplitude[0] /= 2.0
    if n % 2 == 0:
        amplitude[-1] /= 2.0
    return amplitude


def read_cli_csv(path: Path):
    """The CLI's CSV as (header, columns of floats), read with the csv module only."""
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    columns = np.array([[float(cell) for cell in row] for row in rows[1:]], dtype=np.float64)
    return header, columns.T


def fnv1a64(values: np.ndarray) -> str:
    """FNV-1a 64 of float64 little-endian samples, 16 hex digits (as server/storage)."""
    state = 0xCBF29CE484222325
    for byte in np.asarray(values, dtype="<f8").tobytes():
        state = ((state ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{state:016x}"


def cli_ok(server: str, args):
    result = run_cli(server, args)
    if result.returncode != 0:
        raise AssertionError(f"basintwin {' '.join(args)} exited with {result.returncode}:\n"
                             f"{result.stderr}")
    return result


class F11PairAgainstCli(unittest.TestCase):
    """Submit the F11 pair, wait, fetch series and decomposition; compare with the CLI."""

    @classmethod
    def setUpClass(cls):
        cls.server = ServerProcess()
        cls.client = basintwin.Client(cls.server.address, timeout=60)
        cls.tmp = Path(tempfile.mkdtemp(prefix="basintwin-pytest-csv-"))
        cls.submission = cls.client.submit_pair("F11")
        cls.updates = []
        cls.final = cls.client.wait(cls.submission, progress=cls.updates.append, timeout=500)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        (artifacts_dir("server") / "f11_server.log").write_text(cls.server.log())
        cls.server.cleanup()

    def test_submission_is_a_pair_of_twins(self):
        batch = self.submission.batch
        self.assertEqual(batch.kind, "pair")
        self.assertEqual(batch.phases_deg, [0.0, 180.0])
        self.assertEqual([r.phase_deg for r in self.submission.runs], [0.0, 180.0])
        self.assertEqual([r.case_name for r in self.submission.runs], ["F11", "F11"])
        self.assertEqual(self.submission.runs[1].spec["wave"]["phase_deg"], 180.0)

    def test_wait_reports_progress_and_ends_succeeded(self):
        self.assertEqual(self.final.state, "succeeded", self.server.log())
        self.assertTrue(self.updates, "the progress callback was never called")
        self.assertIs(self.updates[-1], self.final)
        self.assertTrue(all(isinstance(u, basintwin.Batch) for u in self.updates))
        progress = [u.progress for u in self.updates]
        self.assertTrue(all(b >= a for a, b in zip(progress, progress[1:])), progress)
        self.assertEqual(progress[-1], 1.0)
        for run_id in self.final.run_ids:
            run = self.client.run(run_id)
            self.assertEqual(run.state, "succeeded")
            # Stored at 1, then started, reported and finished: each change adds 1.
            self.assertGreaterEqual(run.version, 3)
        submitted = {r.id: r.version for r in self.submission.runs}
        self.assertTrue(all(v >= 1 for v in submitted.values()), submitted)

    def test_series_equal_the_cli_export_exactly(self):
        for run in self.submission.runs:
            path = self.tmp / f"run{run.id}.csv"
            cli_ok(self.server.address, ["series", str(run.id), "--out", str(path)])
            header, columns = read_cli_csv(path)
            series = self.client.series(run)
            self.assertEqual(list(series), header)
            self.assertIn("surge", header)
            self.assertIn("eta.WG9", header)
            for name, column in zip(header, columns):
                self.assertEqual(series[name].dtype, np.float64)
                np.testing.assert_array_equal(series[name], column, err_msg=f"run {run.id} {name}")

    def test_series_match_the_stored_checksums(self):
        run = self.submission.runs[1]
        stored = {c.name: c for c in self.client.channels(run)}
        for s in self.client.stream_series(run):
            self.assertEqual(len(s.values), stored[s.name].sample_count, s.name)
            self.assertEqual(fnv1a64(s.values), stored[s.name].checksum, s.name)

    def test_decomposition_equals_the_cli_export_exactly(self):
        path = self.tmp / "parts.csv"
        cli_ok(self.server.address, ["decomposition", str(self.final.id), "--out", str(path)])
        header, columns = read_cli_csv(path)
        decomposition = self.client.decomposition(self.submission)
        self.assertEqual(decomposition.state, "succeeded")
        self.assertEqual(decomposition.run_ids, self.final.run_ids)
        parts = self.client.decomposition_series(self.submission)
        self.assertEqual(list(parts), ["time"] + decomposition.part_names)
        self.assertEqual(list(parts), header)
        for name, column in zip(header, columns):
            np.testing.assert_array_equal(parts[name], column, err_msg=name)

    def test_parts_are_the_half_sum_and_half_difference_of_the_twins(self):
        crest = self.client.series(self.submission.runs[0])
        trough = self.client.series(self.submission.runs[1])
        parts = self.client.decomposition_series(self.submission, channels=["surge", "eta.WG9"])
        dt = crest["time"][1] - crest["time"][0]
        first = int(round((parts["time"][0] - crest["time"][0]) / dt))
        rows = slice(first, first + len(parts["time"]))
        np.testing.assert_allclose(parts["time"], crest["time"][rows], rtol=0, atol=1e-9 * dt)
        for channel in ("surge", "eta.WG9"):
            scale = np.max(np.abs(crest[channel]))
            self.assertGreater(scale, 0.0, channel)
            odd = (crest[channel][rows] - trough[channel][rows]) / 2
            even = (crest[channel][rows] + trough[channel][rows]) / 2
            np.testing.assert_allclose(parts[f"{channel}.odd"], odd, rtol=0,
                                       atol=SEPARATION_RTOL * scale, err_msg=channel)
            np.testing.assert_allclose(parts[f"{channel}.even"], even, rtol=0,
                                       atol=SEPARATION_RTOL * scale, err_msg=channel)
            split = parts[f"{channel}.even_sub"] + parts[f"{channel}.even_super"]
            np.testing.assert_allclose(split, parts[f"{channel}.even"], rtol=0,
                                       atol=SPLIT_RTOL * scale, err_msg=channel)

    def test_summary_is_a_dict_consistent_with_the_parts(self):
        summary = self.client.summary(self.submission)
        self.assertIsInstance(summary, dict)
        by_channel = {c["channel"]: c for c in summary["channels"]}
        parts = self.client.decomposition_series(self.submission, channels="surge")
        self.assertEqual(sorted(parts), ["surge.even", "surge.even_sub", "surge.even_super",
                                         "surge.odd", "time"])
        odd = by_channel["surge"]["parts"]["odd"]
        self.assertEqual(odd["reference"], 0.0)
        self.assertEqual(odd["peak"], np.max(np.abs(parts["surge.odd"])))
        sub = by_channel["surge"]["parts"]["even_sub"]
        self.assertAlmostEqual(sub["ratio_to_odd"], sub["peak"] / odd["peak"], places=12)
        self.assertEqual(sub["peak"],
                         np.max(np.abs(parts["surge.even_sub"] - sub["reference"])))
        # F11 is unidirectional: sway is round-off beside surge (1e-15 m against 0.08 m), so
        # the summary flags it and gives it no ratios (docs/analysis.md, round-off channels).
        self.assertFalse(by_channel["surge"]["negligible"])
        sway = by_channel["sway"]
        self.assertTrue(sway["negligible"])
        self.assertIsNone(sway["parts"]["odd"]["ratio_to_odd"])
        self.assertGreater(sway["parts"]["odd"]["peak"], 0.0)

    def test_summary_is_the_typed_summary_the_server_stored(self):
        # The dict comes from the typed DecompositionSummary; the deprecated summary_json
        # carries the stored summary as text: the two say the same, number for number.
        from basintwin._generated import runs_pb2
        response = self.client._runs.GetDecomposition(
            runs_pb2.GetDecompositionRequest(batch_id=self.submission.batch.id),
            metadata=self.client._metadata, timeout=30)
        self.assertTrue(response.summary.channels)
        stored = json.loads(response.summary_json)
        self.assertEqual(basintwin.summary_dict(response.summary), stored)
        self.assertEqual(self.client.summary(self.submission), stored)

    def test_window_and_decimation_equal_the_cli(self):
        run = self.submission.runs[0]
        path = self.tmp / "window.csv"
        cli_ok(self.server.address, ["series", str(run.id), "--channels", "eta.WG9,surge",
                                     "--from", "25", "--to", "35", "--decimation", "4",
                                     "--out", str(path)])
        header, columns = read_cli_csv(path)
        window = self.client.series(run, ["eta.WG9", "surge"], start_s=25, end_s=35, decimation=4)
        self.assertEqual(list(window), header)
        for name, column in zip(header, columns):
            np.testing.assert_array_equal(window[name], column, err_msg=name)
        self.assertGreaterEqual(window["time"][0], 25.0)
        self.assertLessEqual(window["time"][-1], 35.0)
        self.assertAlmostEqual(window["time"][1] - window["time"][0], 4 * 0.005, places=12)

    def test_spectra_equal_numpy_of_the_series(self):
        run = self.submission.runs[0]
        series = self.client.series(run, ["eta.WG9", "surge"])
        spectra = self.client.spectra(run, ["eta.WG9", "surge"])
        self.assertEqual(list(spectra), ["eta.WG9", "surge"])
        dt = series["time"][1] - series["time"][0]
        for name, spectrum in spectra.items():
            n = len(series[name])
            self.assertEqual(spectrum.record_samples, n)
            self.assertEqual(spectrum.window, "rectangular")
            self.assertAlmostEqual(spectrum.df_hz * n * dt, 1.0, places=9)
            expected = reference_spectrum(series[name])
            self.assertEqual(len(spectrum.amplitude), len(expected))
            np.testing.assert_allclose(spectrum.amplitude, expected, rtol=0,
                                       atol=SPECTRUM_RTOL * expected.max(), err_msg=name)
            np.testing.assert_allclose(spectrum.frequency_hz,
                                       np.arange(len(expected)) * spectrum.df_hz, rtol=1e-15)

    def test_part_spectra_up_to_a_frequency(self):
        spectra = self.client.decomposition_spectra(self.submission, channels="surge",
                                                    max_frequency_hz=2.0)
        self.assertEqual(sorted(spectra), ["surge.even", "surge.even_sub", "surge.even_super",
                                           "surge.odd"])
        odd = spectra["surge.odd"]
        self.assertLessEqual(odd.frequency_hz[-1], 2.0)
        self.assertGreater(odd.frequency_hz[-1] + odd.df_hz, 2.0)
        parts = self.client.decomposition_series(self.submission, channels="surge.odd")
        expected = reference_spectrum(parts["surge.odd"])[:len(odd.amplitude)]
        np.testing.assert_allclose(odd.amplitude, expected, rtol=0,
                                   atol=SPECTRUM_RTOL * expected.max())
        # The odd part of surge lives at the wave frequencies (fp = 1/Tp = 0.49 Hz for F11),
        # its even sub part below them.
        self.assertAlmostEqual(odd.frequency_hz[np.argmax(odd.amplitude)], 1 / 2.024, delta=0.15)
        sub = spectra["surge.even_sub"]
        self.assertLess(sub.frequency_hz[np.argmax(sub.amplitude)], 0.3)

    def test_dataframe_holds_the_same_numbers(self):
        frame = self.client.series(self.submission.runs[0], ["surge", "pitch"], as_frame=True)
        arrays = self.client.series(self.submission.runs[0], ["surge", "pitch"])
        self.assertEqual(list(frame.columns), ["surge", "pitch"])
        self.assertEqual(frame.index.name, "time")
        np.testing.assert_array_equal(frame.index.to_numpy(), arrays["time"])
        np.testing.assert_array_equal(frame["pitch"].to_numpy(), arrays["pitch"])

    def test_listing_finds_the_pair(self):
        runs = self.client.runs(batch=self.final)
        self.assertEqual([r.id for r in runs], self.final.run_ids)
        self.assertEqual([r.id for r in self.client.runs(state="succeeded", case="F11")],
                         self.final.run_ids)
        self.assertIn(self.final.id, [b.id for b in self.client.batches(kind="pair")])

    def test_newest_first_listing_pages_on_the_server(self):
        newest = self.client.runs(newest_first=True)
        self.assertEqual([r.id for r in newest], sorted((r.id for r in newest), reverse=True))
        self.assertEqual([r.id for r in newest], [r.id for r in reversed(self.client.runs())])
        self.assertEqual([r.id for r in self.client.runs(newest_first=True, limit=1)],
                         [newest[0].id])
        crest, trough = self.final.run_ids
        self.assertEqual([r.id for r in self.client.runs(batch=self.final, before=trough,
                                                         newest_first=True)], [crest])
        self.assertEqual(self.client.batches(newest_first=True, limit=1)[0].id,
                         max(b.id for b in self.client.batches()))
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.runs(limit=0)
        self.assertIn("limit = 0", str(caught.exception))

    def test_resubmission_is_answered_from_stored_results(self):
        again = self.client.submit_pair("F11")
        self.assertEqual(again.reused_runs, 2)
        self.assertEqual([r.reused_from_run_id for r in again.runs], self.final.run_ids)
        self.assertEqual(self.client.wait(again, timeout=120).state, "succeeded")


class Errors(unittest.TestCase):
    """Bad input raises BasinTwinError with the gRPC status and the field at fault."""

    @classmethod
    def setUpClass(cls):
        cls.server = ServerProcess()
        cls.client = basintwin.Client(cls.server.address)
        cls.f11 = cls.client.case("F11").spec

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.cleanup()

    def bad_tp_spec(self):
        spec = json.loads(json.dumps(self.f11))
        spec["wave"]["tp"] = -1
        return spec

    def test_invalid_spec_names_the_field(self):
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.submit_run(self.bad_tp_spec())
        error = caught.exception
        self.assertEqual(error.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertEqual(error.field, "wave.tp")
        self.assertIn("wave.tp = -1", error.message)
        self.assertIn("wave.tp = -1", error.details)
        self.assertEqual(self.client.runs(case="F11"), [], "a refused spec must queue nothing")

    def test_invalid_pair_and_batch_name_the_field(self):
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.submit_pair(self.bad_tp_spec())
        self.assertEqual(caught.exception.field, "wave.tp")
        self.assertTrue(caught.exception.details.startswith("base_specs_json[0]: "))
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.submit_batch(["F11", self.bad_tp_spec()])
        self.assertEqual(caught.exception.field, "wave.tp")
        self.assertIn("base_specs_json[1]", caught.exception.details)

    def test_several_problems_name_every_field(self):
        spec = self.bad_tp_spec()
        spec["wave"]["hs"] = -0.1
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.submit_run(spec)
        self.assertIn("wave.tp", caught.exception.fields)
        self.assertIn("wave.hs", caught.exception.fields)

    def test_invalid_sweep_names_the_field(self):
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.submit_sweep("F11", steepness=[1.0, -1.0])
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertEqual(caught.exception.field, "steepness_scales[1]")

    def test_validate_case_reproduces_the_catalogue_row(self):
        validation = self.client.validate_case("F11")
        row = next(c for c in self.client.cases() if c.name == "F11")
        self.assertEqual(validation.case_name, "F11")
        self.assertEqual(dataclasses.replace(validation.summary, spec=None), row)
        self.assertEqual(validation.canonical_spec, self.f11)
        mine = json.loads(json.dumps(self.f11))
        mine["name"] = "my-f11"
        mine["wave"]["tp"] = 2.2
        del mine["wave"]["gamma"]
        validation = self.client.validate_case(mine)
        self.assertEqual(validation.case_name, "my-f11")
        self.assertEqual(validation.summary.tp_s, 2.2)
        self.assertEqual(validation.canonical_spec["wave"]["gamma"], 3.3)  # the default
        self.assertEqual(self.client.runs(case="my-f11"), [], "validation queues nothing")

    def test_the_explicit_spec_takes_an_edited_duration(self):
        # docs/cases.md, "Derived fields and edits": F14's own fields with a 200 s duration get
        # ceil(band x 2 x 200 s) + 1 components; the paper's focus time of 30 s stays.
        f14 = self.client.case("F14")
        self.assertNotIn("n_frequencies", f14.explicit_spec["wave"])
        edited = dict(f14.explicit_spec, name="f14-200s", duration=200)
        wave = self.client.validate_case(edited).canonical_spec["wave"]
        band = wave["f_max_hz"] - wave["f_min_hz"]
        self.assertEqual(wave["n_frequencies"], math.ceil(band * 400 - 1e-9) + 1)
        self.assertEqual(wave["focus_time"], 30)

    def test_validate_case_names_every_bad_field(self):
        spec = self.bad_tp_spec()
        spec["wave"]["hs"] = -0.1
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.validate_case(spec)
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("wave.tp", caught.exception.fields)
        self.assertIn("wave.hs", caught.exception.fields)

    def test_failed_decomposition_is_a_record_with_its_error(self):
        first = self.client.upload({"surge": np.sin(np.arange(400) * 0.1)}, 0.0, "mismatched",
                                   start_time_s=0.0, dt_s=0.01)
        second = self.client.upload({"surge": np.sin(np.arange(300) * 0.1)}, 180.0, "mismatched",
                                    start_time_s=0.0, dt_s=0.02, pair_with=first.run)
        self.assertEqual(self.client.wait(second, timeout=120).state, "failed")
        decomposition = self.client.decomposition(second)
        self.assertEqual(decomposition.state, "failed")
        self.assertIn("sampling rate differs", decomposition.error)
        self.assertEqual(decomposition.parts, [])
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.decomposition_series(second)
        self.assertEqual(caught.exception.code, grpc.StatusCode.FAILED_PRECONDITION)

    def test_unknown_ids_and_names_are_not_found(self):
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.run(4242)
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertIsNone(caught.exception.field)
        self.assertIn("4242", caught.exception.message)
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.submit_pair("F99")
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.decomposition(4242)
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)

    def test_unknown_channel_names_the_channel(self):
        upload = self.client.upload({"time": [0.0, 0.1, 0.2], "surge": [0.0, 1.0, 0.0]}, 0.0,
                                    "channel-test", kind="single")
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.series(upload.run, "pitch")
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertEqual(caught.exception.field, "channel")
        self.assertIn("surge", caught.exception.message)

    def test_client_side_checks_name_the_argument(self):
        cases = [
            (lambda: self.client.submit_run("F11", phase_deg=400), "phase_deg"),
            (lambda: self.client.series(0), "run"),
            (lambda: self.client.series(1, start_s=30, end_s=20), "end_s"),
            (lambda: self.client.runs(state="done"), "state"),
            (lambda: self.client.wait(5), "target"),
            (lambda: self.client.upload({"time": [0, 1, 3], "surge": [0, 1, 2]}, 0, "x"),
             "data['time']"),
            (lambda: self.client.upload({"surge": [0, 1, 2]}, 0, "x"), "time"),
            (lambda: self.client.upload({"time": [0, 1], "surge": [0, 1, 2]}, 0, "x"),
             "data['time']"),
            (lambda: basintwin.Client("localhost"), "server"),
        ]
        for call, field in cases:
            with self.subTest(field=field):
                with self.assertRaises(basintwin.BasinTwinError) as caught:
                    call()
                self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
                self.assertEqual(caught.exception.field, field)
        self.assertEqual(self.client.runs(case="F11"), [])

    def test_no_server_is_one_sentence(self):
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        with basintwin.Client(f"127.0.0.1:{port}", timeout=5) as nowhere:
            with self.assertRaises(basintwin.BasinTwinError) as caught:
                nowhere.cases()
        self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE)
        self.assertIn(f"no BasinTwin server is answering at 127.0.0.1:{port}",
                      caught.exception.message)


class Uploads(unittest.TestCase):
    """Measured records from arrays and CSV round-trip; uploaded twins pair and decompose."""

    @classmethod
    def setUpClass(cls):
        cls.server = ServerProcess()
        cls.client = basintwin.Client(cls.server.address)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.cleanup()

    @staticmethod
    def record(phase_sign: float):
        # A focused-group-like record: odd part +-eta, even part 0.3 eta^2 + a slow drift.
        # 20000 samples so that each channel spans three upload chunks of 8192.
        t = 5.0 + np.arange(20000) * 0.005
        eta = 0.08 * np.cos(2 * np.pi * 0.5 * (t - 30.0)) * np.exp(-((t - 30.0) / 6.0) ** 2)
        drift = 0.01 * np.exp(-((t - 40.0) / 10.0) ** 2)
        return {"time": t,
                "eta.WG9": phase_sign * eta + 0.3 * eta ** 2,
                "surge": phase_sign * 0.5 * eta + drift,
                "tension.ML1": 40.0 + phase_sign * 3.0 * eta}

    def test_arrays_round_trip_and_twins_decompose(self):
        crest, trough = self.record(+1.0), self.record(-1.0)
        first = self.client.upload(crest, 0.0, "basin-run-42", metadata={"basin": "DHI"})
        self.assertEqual(first.run.source, "measured")
        self.assertEqual(first.run.state, "succeeded")
        self.assertEqual(first.batch.kind, "pair")
        self.assertEqual(first.run.spec["units"],
                         {"eta.WG9": "m", "surge": "m", "tension.ML1": "N"})
        back = self.client.series(first.run)
        self.assertEqual(list(back), list(crest))
        for name in ("eta.WG9", "surge", "tension.ML1"):
            np.testing.assert_array_equal(back[name], crest[name], err_msg=name)
        # Times are rebuilt from start + i * dt with dt = (t[-1] - t[0]) / (n - 1).
        np.testing.assert_allclose(back["time"], crest["time"], rtol=0, atol=1e-9)
        stored = {c.name: c for c in self.client.channels(first.run)}
        self.assertEqual(stored["surge"].sample_count, 20000)
        self.assertEqual(fnv1a64(crest["surge"]), stored["surge"].checksum)

        second = self.client.upload(trough, 180.0, "basin-run-42", pair_with=first.run)
        self.assertEqual(second.batch.id, first.batch.id)
        final = self.client.wait(second, timeout=120)
        self.assertEqual(final.state, "succeeded")
        parts = self.client.decomposition_series(final, channels="eta.WG9")
        scale = np.max(np.abs(crest["eta.WG9"]))
        odd = (crest["eta.WG9"] - trough["eta.WG9"]) / 2
        even = (crest["eta.WG9"] + trough["eta.WG9"]) / 2
        np.testing.assert_allclose(parts["eta.WG9.odd"], odd, rtol=0, atol=SEPARATION_RTOL * scale)
        np.testing.assert_allclose(parts["eta.WG9.even"], even, rtol=0,
                                   atol=SEPARATION_RTOL * scale)

    def test_csv_round_trip_and_the_cli_reads_the_same_file(self):
        data = self.record(+1.0)
        path = Path(tempfile.mkdtemp(prefix="basintwin-pytest-up-")) / "crest.csv"
        basintwin.write_csv(path, data)
        self.assertEqual(basintwin.read_csv(path).keys(), data.keys())
        uploaded = self.client.upload_csv(path, 0.0, "csv-upload", kind="single")
        self.assertEqual(uploaded.batch.kind, "single")
        back = self.client.series(uploaded.run)
        for name in ("eta.WG9", "surge", "tension.ML1"):
            np.testing.assert_array_equal(back[name], data[name], err_msg=name)
        # The CLI uploads the same file to the same numbers.
        result = cli_ok(self.server.address, ["--output", "json", "upload", str(path),
                                              "--phase", "0", "--label", "cli-upload",
                                              "--kind", "single"])
        cli_run = json.loads(result.stdout)["run"]["id"]
        cli_channels = {c.name: c.checksum for c in self.client.channels(cli_run)}
        ours = {c.name: c.checksum for c in self.client.channels(uploaded.run)}
        self.assertEqual(cli_channels, ours)

    def test_bad_samples_name_the_field(self):
        data = self.record(+1.0)
        data["surge"] = data["surge"].copy()
        data["surge"][7] = math.nan
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.upload(data, 0.0, "nan-upload")
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertEqual(caught.exception.field, "channels[1].values[7]")

    def test_spectrum_of_sinusoids_on_bins(self):
        # Analytic reference: 400 samples at 0.01 s put 1 Hz and 2.5 Hz on bins 4 and 10
        # (df = 0.25 Hz); a sinusoid of amplitude a on a bin shows as a, the mean as itself
        # (docs/analysis.md), every other bin as round-off.
        t = np.arange(400) * 0.01
        x = 0.05 + 0.3 * np.cos(2 * np.pi * 1.0 * t + 0.4) + 0.02 * np.cos(2 * np.pi * 2.5 * t)
        uploaded = self.client.upload({"heave": x}, 0.0, "sines", start_time_s=0.0, dt_s=0.01,
                                      kind="single")
        spectrum = self.client.spectra(uploaded.run)["heave"]
        self.assertEqual(spectrum.df_hz, 0.25)
        expected = np.zeros(201)
        expected[[0, 4, 10]] = [0.05, 0.3, 0.02]
        np.testing.assert_allclose(spectrum.amplitude, expected, rtol=0, atol=1e-12)
        self.assertEqual(spectrum.frequency_hz[4], 1.0)

    def test_compare_equals_the_metrics_computed_here(self):
        # Reference: the metrics' definitions (docs/server.md, proto ChannelComparison)
        # evaluated with numpy on the uploaded arrays; B is A scaled by 1.1 and delayed by
        # 0.25 s (25 samples) on surge, A plus 0.01 on pitch.
        dt = 0.01
        t = np.arange(2000) * dt
        group = lambda tt: np.cos(2 * np.pi * 0.5 * (tt - 8)) * np.exp(-((tt - 8) / 3) ** 2)
        a = {"time": t, "surge": group(t), "pitch": 2 * group(t)}
        b = {"time": t, "surge": 1.1 * group(t - 0.25), "pitch": 2 * group(t) + 0.01}
        run_a = self.client.upload(a, 0.0, "compare-a", kind="single").run
        run_b = self.client.upload(b, 0.0, "compare-b", kind="single").run
        comparisons = self.client.compare(run_a, run_b)
        self.assertEqual(list(comparisons), ["surge", "pitch"])
        for name, c in comparisons.items():
            x, y = a[name], b[name]
            rms_diff = np.sqrt(np.mean((y - x) ** 2))
            expected = {"peak_a": np.max(np.abs(x)), "peak_b": np.max(np.abs(y)),
                        "peak_ratio": np.max(np.abs(y)) / np.max(np.abs(x)),
                        "rms_diff": rms_diff, "nrmse": rms_diff / np.sqrt(np.mean(x ** 2)),
                        "correlation": np.corrcoef(x, y)[0, 1]}
            for metric, value in expected.items():
                self.assertAlmostEqual(getattr(c, metric) / value, 1.0,
                                       delta=COMPARE_RTOL, msg=f"{name} {metric}")
            self.assertEqual((c.samples, c.start_time_s), (2000, 0.0))
            self.assertAlmostEqual(c.end_time_s, t[-1], places=12)
        self.assertAlmostEqual(comparisons["surge"].lag_s, 0.25, delta=LAG_TOLERANCE_STEPS * dt)
        self.assertAlmostEqual(comparisons["surge"].correlation_at_lag, 1.0, places=9)
        self.assertAlmostEqual(comparisons["pitch"].lag_s, 0.0, delta=LAG_TOLERANCE_STEPS * dt)

        # A window: A's samples in [5, 12] s; the DataFrame holds the same numbers.
        window = self.client.compare(run_a, run_b, "surge", from_s=5.0, to_s=12.0)["surge"]
        self.assertEqual(window.samples, int(np.sum((t >= 5.0 - 1e-9) & (t <= 12.0 + 1e-9))))
        self.assertAlmostEqual(window.start_time_s, 5.0, places=12)
        frame = self.client.compare(run_a, run_b, as_frame=True)
        self.assertEqual(list(frame.index), ["surge", "pitch"])
        self.assertEqual(frame.loc["surge", "nrmse"], comparisons["surge"].nrmse)

        # The CLI's compare asks the same rpc: the same numbers.
        result = cli_ok(self.server.address, ["--output", "json", "compare", str(run_a.id),
                                              str(run_b.id)])
        for row in json.loads(result.stdout)["channels"]:
            ours = comparisons[row["channel"]]
            for metric in ("nrmse", "correlation", "peak_ratio", "lag_s", "rms_diff"):
                self.assertEqual(row[metric], getattr(ours, metric), f"{row['channel']} {metric}")

    def test_compare_on_the_reference_grid(self):
        # B sampled twice as fast as A: A's times are B's even samples, so B is taken at
        # them exactly (no interpolation) and the two agree to the rounding of the times.
        slow = np.arange(1000) * 0.01
        fast = np.arange(2000) * 0.005
        signal = lambda tt: 0.1 * np.sin(2 * np.pi * 0.7 * tt)
        run_a = self.client.upload({"time": slow, "heave": signal(slow)}, 0.0, "grid-a",
                                   kind="single").run
        run_b = self.client.upload({"time": fast, "heave": signal(fast)}, 0.0, "grid-b",
                                   kind="single").run
        c = self.client.compare(run_a, run_b)["heave"]
        self.assertEqual(c.samples, 1000)
        self.assertLess(c.nrmse, 1e-12)
        self.assertAlmostEqual(c.correlation, 1.0, places=12)

    def test_compare_errors(self):
        t = np.arange(100) * 0.01
        run_a = self.client.upload({"time": t, "surge": np.sin(t)}, 0.0, "err-a",
                                   kind="single").run
        run_b = self.client.upload({"time": t, "surge": np.cos(t)}, 0.0, "err-b",
                                   kind="single").run
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.compare(run_a, run_b, "heave")
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertEqual(caught.exception.field, "channels")  # the request field
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.compare(run_a, run_b, from_s=30.0, to_s=40.0)
        self.assertEqual(caught.exception.code, grpc.StatusCode.FAILED_PRECONDITION)
        self.assertIn("share no time span", caught.exception.message)
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.compare(run_a, run_b, from_s=0.5, to_s=0.5)
        self.assertEqual(caught.exception.field, "to_s")

    def test_explicit_grid(self):
        uploaded = self.client.upload({"pitch": [0.0, 0.5, 1.0, 0.5]}, 90.0, "grid",
                                      start_time_s=2.0, dt_s=0.25, kind="four_phase")
        self.assertEqual(uploaded.batch.kind, "four_phase")
        [channel] = self.client.channels(uploaded.run)
        self.assertEqual((channel.start_time_s, channel.dt_s, channel.sample_count), (2.0, 0.25, 4))
        self.assertEqual(uploaded.run.spec["units"], {"pitch": "deg"})


# The calibration fits: one free parameter, the built-in TetraSub's heave linear damping, and a
# measurement simulated by the server from the unmodified built-in (no noise). The truth is
# read from the shipped definition (engine/floaters/data/tetrasub-1to40.json), not written
# here. The fit starts at half of it; Levenberg-Marquardt on a noise-free record whose model
# contains the truth converges to it to its tolerances (function_tolerance 1e-10): a relative
# error of 1e-4 is far above that and far below any wrong answer (a fit that did not move
# stays 50 % off).
CALIBRATION_RTOL = 1e-4
DAMPING_PATH = "damping.linear[2]"


def builtin_tetrasub() -> dict:
    source = os.environ.get("BASINTWIN_SOURCE_DIR")
    if not source:
        raise unittest.SkipTest("BASINTWIN_SOURCE_DIR is not set (CTest sets it)")
    with open(Path(source) / "engine/floaters/data/tetrasub-1to40.json") as handle:
        return json.load(handle)


def heave_decay_case(duration: float = 20.0) -> dict:
    return {"name": "heave-decay", "wave": {"type": "still"}, "gauges": ["WG9"],
            "duration": duration, "output_rate_hz": 10, "initial_offset": {"heave": 0.03}}


def damping_fit(measured: dict, calibrated_id: str, duration: float = 20.0) -> dict:
    truth = builtin_tetrasub()["damping"]["linear"][2]
    return {
        "name": "heave damping fit", "floater": "tetrasub-1to40", "calibrated_id": calibrated_id,
        "parameters": [{"path": DAMPING_PATH, "initial": 0.5 * truth, "lower": 0.0,
                        "upper": 10.0 * truth, "scale": truth}],
        "targets": [{"name": "heave decay", "type": "record", "case": heave_decay_case(duration),
                     "channels": ["heave"], "uncertainty": 1e-4, "measured": measured}],
        "solver": {"max_iterations": 30}}


class Calibrations(unittest.TestCase):
    """Calibrations as server jobs from Python: submit, follow, read the result and the fitted
    floater, list, cancel, refuse (docs/calibration.md, "The server job")."""

    @classmethod
    def setUpClass(cls):
        cls.server = ServerProcess()
        cls.client = basintwin.Client(cls.server.address, timeout=60)
        cls.tmp = Path(tempfile.mkdtemp(prefix="basintwin-pytest-cal-"))
        cls.truth = builtin_tetrasub()["damping"]["linear"][2]

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        (artifacts_dir("server") / "calibration_server.log").write_text(cls.server.log())
        cls.server.cleanup()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def assert_recovered(self, calibration: basintwin.Calibration):
        self.assertEqual(calibration.state, "succeeded", calibration.error)
        detailed = self.client.calibration(calibration)
        fitted = detailed.result["parameters"][0]
        self.assertEqual(fitted["path"], DAMPING_PATH)
        self.assertLess(abs(fitted["final"] - self.truth), CALIBRATION_RTOL * self.truth,
                        fitted)
        # The fitted floater carries the fitted value where the path points.
        self.assertEqual(detailed.floater["damping"]["linear"][2], fitted["final"])
        self.assertEqual(detailed.floater["id"], calibration.calibrated_floater)
        return detailed

    def test_a_fit_is_followed_to_the_truth_and_its_floater_is_named(self):
        submitted = self.client.calibrate(damping_fit({"simulate": "tetrasub-1to40"},
                                                      "tetrasub-py-fit"), label="from python")
        self.assertIsInstance(submitted, basintwin.Calibration)
        self.assertIn(submitted.state, ("queued", "running"))
        self.assertEqual(submitted.label, "from python")
        self.assertEqual(submitted.base_floater, "tetrasub-1to40")
        self.assertEqual(submitted.calibrated_floater, "tetrasub-py-fit")
        self.assertIsNone(submitted.result, "a submission's record has no details")
        updates = []
        final = self.client.wait(submitted, progress=updates.append, timeout=300)
        self.assertIsInstance(final, basintwin.Calibration)
        self.assertIs(updates[-1], final)
        self.assertTrue(all(isinstance(u, basintwin.Calibration) for u in updates))
        runs = [u.progress.engine_runs for u in updates]
        self.assertTrue(all(b >= a for a, b in zip(runs, runs[1:])), runs)
        self.assertEqual(final.progress.stage, "done")
        self.assertEqual(final.progress.termination, "CONVERGENCE")
        self.assertLess(final.progress.cost, final.progress.initial_cost)
        self.assertGreater(final.progress.engine_runs, 0)
        detailed = self.assert_recovered(final)
        self.assertEqual(detailed.spec["calibrated_id"], "tetrasub-py-fit")
        self.assertEqual([h["iteration"] for h in detailed.history],
                         list(range(len(detailed.history))))
        self.assertTrue(detailed.curves, "a record target has its curves")
        # Listed, filtered by state; and it has ended, so a cancel is refused.
        self.assertIn(final.id, [c.id for c in self.client.calibrations()])
        self.assertIn(final.id, [c.id for c in self.client.calibrations(state="succeeded")])
        self.assertNotIn(final.id, [c.id for c in self.client.calibrations(state="queued")])
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.cancel(final)
        self.assertEqual(caught.exception.code, grpc.StatusCode.FAILED_PRECONDITION)
        # A case may name the fitted floater at once.
        case = heave_decay_case()
        case["floater"] = final.calibrated_floater
        self.assertEqual(self.client.validate_case(case).canonical_spec["floater"]["id"],
                         final.calibrated_floater)

    def test_a_csv_record_next_to_the_spec_file_is_sent_inline(self):
        # The measurement as a basin record would come: a CSV of the truth's heave decay,
        # simulated offline by the server binary, next to the spec file that names it.
        case = heave_decay_case()
        case["floater"] = "tetrasub-1to40"
        (self.tmp / "measured-case.json").write_text(json.dumps(case))
        subprocess.run([str(bin_dir() / "basintwin-server"), "simulate", "--spec",
                        str(self.tmp / "measured-case.json"), "--channels", "heave", "--out",
                        str(self.tmp / "heave.csv")], check=True, capture_output=True)
        spec_file = self.tmp / "fit.json"
        spec_file.write_text(json.dumps(damping_fit({"csv": "heave.csv"}, "tetrasub-py-csv")))
        final = self.client.wait(self.client.calibrate(spec_file), timeout=300)
        detailed = self.assert_recovered(final)
        measured = detailed.spec["targets"][0]["measured"]
        self.assertNotIn("csv", measured)
        self.assertEqual(measured["csv_text"], (self.tmp / "heave.csv").read_text())

    def test_a_running_fit_is_cancelled(self):
        # 300 s decays: each engine run some tenths of a second, the fit many seconds.
        submitted = self.client.calibrate(damping_fit({"simulate": "tetrasub-1to40"},
                                                      "tetrasub-py-cancel", duration=300.0))
        deadline = time.monotonic() + 60
        while self.client.calibration(submitted, details=False).state != "running":
            self.assertLess(time.monotonic(), deadline, "the fit never started")
            time.sleep(0.05)
        # A running fit stops at its runs in flight: the cancel's own record may still say
        # running; the watch sees it end.
        cancelled = self.client.cancel(calibration=submitted.id)
        self.assertIn(cancelled.state, ("running", "cancelled"))
        final = self.client.wait(cancelled, timeout=60)
        self.assertEqual(final.state, "cancelled")
        self.assertGreater(final.finished_at_unix_ms, 0)
        self.assertIsNone(self.client.calibration(final).floater, "a cancelled fit fits nothing")

    def test_a_bad_spec_names_the_field_and_queues_nothing(self):
        spec = damping_fit({"simulate": "tetrasub-1to40"}, "tetrasub-py-bad")
        spec["parameters"][0]["path"] = "heave_plates[9].axial_cd"
        before = [c.id for c in self.client.calibrations()]
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.calibrate(spec)
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("parameters[0].path", caught.exception.details)
        self.assertEqual([c.id for c in self.client.calibrations()], before)
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.calibrate(self.tmp / "no-such-spec.json")
        self.assertEqual(caught.exception.field, "spec")
        missing = damping_fit({"csv": "no-such.csv"}, "tetrasub-py-missing")
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.calibrate(missing)
        self.assertEqual(caught.exception.field, "targets[0].measured.csv")
        with self.assertRaises(basintwin.BasinTwinError) as caught:
            self.client.calibration(987654)
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)


class Reconnect(unittest.TestCase):
    """wait() follows a run across a kill -9 and a restart of the server (same data dir and
    port): the restarted server queues the interrupted run again and the wait returns its
    final record. The testbed server (the real serve code over the sine test engine) runs a
    2 s spec at 25 ms of wall time per step, about 5 s: long enough to kill it midway."""

    SLOW = {"name": "F11", "wave": {"type": "focused", "focus_amplitude": 0.01, "tp": 1.0},
            "duration": 2.0, "dt": 0.01, "step_sleep_us": 25000}

    def test_wait_survives_a_server_restart(self):
        first = ServerProcess(program="basintwin-server-testbed", extra_args=["--grace", "0.5"])
        second = None
        try:
            outcome = {}
            with basintwin.Client(first.address) as client:
                submission = client.submit_run(self.SLOW)

                heard = threading.Event()

                def follow():
                    try:
                        outcome["run"] = client.wait(submission.runs[0], reconnect=60,
                                                     progress=lambda run: heard.set())
                    except Exception as error:  # reported by the assertion below
                        outcome["error"] = error

                waiter = threading.Thread(target=follow)
                waiter.start()
                # The wait has heard the server (a server never heard is not waited for) and
                # the run is executing.
                self.assertTrue(heard.wait(60))
                deadline = time.monotonic() + 60
                while ") RUNNING" not in first.log() and time.monotonic() < deadline:
                    time.sleep(0.02)
                self.assertIn(") RUNNING", first.log())
                first.kill()
                time.sleep(0.5)
                second = ServerProcess(program="basintwin-server-testbed", data_dir=first.data_dir,
                                       listen=first.address, log_name="second.log",
                                       extra_args=["--grace", "0.5"])
                waiter.join(120)
                self.assertFalse(waiter.is_alive())
            self.assertNotIn("error", outcome, outcome.get("error"))
            self.assertEqual(outcome["run"].state, "succeeded")
            self.assertIn("RUNNING, attempt 2", second.log())
            with basintwin.Client(second.address) as client:
                with self.assertRaises(basintwin.BasinTwinError) as caught:
                    client.wait(submission.runs[0], reconnect=-1)
                self.assertEqual(caught.exception.field, "reconnect")
        finally:
            if second is not None:
                second.cleanup()
            first.cleanup()


class Tls(unittest.TestCase):
    """The client over TLS against the shipped server with --tls-cert/--tls-key: a
    self-signed P-256 certificate for 127.0.0.1 made with the openssl command; a client that
    trusts it (tls_ca) submits a run, waits for it and reads its series; a plaintext client
    and a client that trusts another certificate are refused as UNAVAILABLE."""

    @staticmethod
    def _certificate(folder: Path, name: str) -> tuple:
        cert, key = folder / f"{name}-cert.pem", folder / f"{name}-key.pem"
        subprocess.run(["/usr/bin/openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                        "ec_paramgen_curve:prime256v1", "-nodes", "-keyout", str(key), "-out",
                        str(cert), "-days", "2", "-subj", "/CN=localhost", "-addext",
                        "subjectAltName=IP:127.0.0.1,DNS:localhost"],
                       check=True, capture_output=True)
        return cert, key

    def test_client_over_tls(self):
        folder = Path(tempfile.mkdtemp(prefix="basintwin-pytest-tls-"))
        cert, key = self._certificate(folder, "server")
        stranger, _ = self._certificate(folder, "stranger")
        server = ServerProcess(["--tls-cert", str(cert), "--tls-key", str(key)])
        try:
            with basintwin.Client(server.address, tls_ca=cert) as client:
                submission = client.submit_run("F11")
                run = client.wait(submission.runs[0], timeout=300)
                self.assertEqual(run.state, "succeeded", server.log())
                series = client.series(run, ["eta.WG9"])
                self.assertEqual(len(series["eta.WG9"]), len(series["time"]))
                self.assertGreater(len(series["time"]), 1000)
            for options, why in ((dict(), "plaintext"), (dict(tls_ca=stranger), "another CA")):
                with basintwin.Client(server.address, timeout=10, **options) as client:
                    with self.assertRaises(basintwin.BasinTwinError, msg=why) as caught:
                        client.cases()
                    self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE, why)
        finally:
            server.cleanup()
            shutil.rmtree(folder, ignore_errors=True)


class Token(unittest.TestCase):
    """A server with a token refuses calls without it (UNAUTHENTICATED)."""

    def test_token_is_sent(self):
        token_file = Path(tempfile.mkdtemp(prefix="basintwin-pytest-token-")) / "token"
        token_file.write_text("python-client-test-token-0123456789\n")
        server = ServerProcess(["--auth-token-file", str(token_file)])
        try:
            with basintwin.Client(server.address, token="") as anonymous:
                with self.assertRaises(basintwin.BasinTwinError) as caught:
                    anonymous.cases()
            self.assertEqual(caught.exception.code, grpc.StatusCode.UNAUTHENTICATED)
            self.assertIsNone(caught.exception.field)
            with basintwin.Client(server.address, token="python-client-test-token-0123456789") as c:
                self.assertIn("F14", [case.name for case in c.cases()])
        finally:
            server.cleanup()


if __name__ == "__main__":
    unittest.main()
