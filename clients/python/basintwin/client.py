"""``basintwin.Client``: a BasinTwin server from Python, without writing gRPC code.

Every method is one or a few calls of the ``basintwin.v1`` services (proto/basintwin/v1);
docs/python.md is the reference. Failed calls raise :class:`basintwin.BasinTwinError`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from typing import Any, Callable, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import grpc
import numpy as np

from basintwin._generated import (calibration_pb2, calibration_pb2_grpc, catalog_pb2,
                                  catalog_pb2_grpc, runs_pb2, runs_pb2_grpc)
from basintwin.errors import BasinTwinError
from basintwin.records import (BATCH_KINDS, RUN_STATES, Batch, Calibration, Case, CaseValidation,
                               Channel, Comparison, Decomposition, Run, Spectrum, Submission,
                               Upload)
from basintwin.series import (Series, assemble_chunks, read_csv, series_dict, to_dataframe,
                              uniform_grid, unit_of)

__all__ = ["Client", "DEFAULT_SERVER", "PAIR_PHASES", "FOUR_PHASES", "inline_csv_records"]

DEFAULT_SERVER = "127.0.0.1:50051"
PAIR_PHASES = (0.0, 180.0)
FOUR_PHASES = (0.0, 90.0, 180.0, 270.0)

# Largest message either way [bytes], as the server's limit (docs/server.md).
_MAX_MESSAGE_BYTES = 16 * 1024 * 1024
# Samples per UploadData message: 8192 float64 = 64 KiB, as the CLI
# (client-cli/upload_commands.cpp).
UPLOAD_CHUNK_SAMPLES = 8192

CaseLike = Union[str, Mapping[str, Any], "os.PathLike[str]"]
RunLike = Union[int, Run]
BatchLike = Union[int, Batch, Submission]
CalibrationLike = Union[int, Calibration]
SpecLike = Union[Mapping[str, Any], "os.PathLike[str]"]
Channels = Union[None, str, Sequence[str]]


def _id_of(value: Any, what: str) -> int:
    """The id of a record or an int; BasinTwinError naming ``what`` otherwise."""
    if isinstance(value, (Run, Batch, Calibration)):
        return value.id
    if isinstance(value, Submission) and what == "batch":
        return value.batch.id
    if isinstance(value, Upload):
        return value.run.id if what == "run" else value.batch.id
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value > 0:
        return int(value)
    raise BasinTwinError.invalid(what, repr(value), f"a {what} id (an int > 0) or a {what} record")


def _channel_list(channels: Channels, what: str = "channels") -> List[str]:
    if channels is None:
        return []
    names = [channels] if isinstance(channels, str) else list(channels)
    for name in names:
        if not isinstance(name, str) or not name:
            raise BasinTwinError.invalid(what, repr(channels), "channel names (non-empty strings)")
    return names


def _enum_value(enum_type, prefix: str, value: Optional[str], field: str, words) -> int:
    """An enum filter from "succeeded", "SUCCEEDED" or "RUN_STATE_SUCCEEDED"; 0 for None."""
    if value is None or value == "":
        return 0
    name = str(value).upper().replace("-", "_")
    if not name.startswith(prefix):
        name = prefix + name
    try:
        number = enum_type.Value(name)
    except ValueError:
        number = 0
    if number == 0:
        raise BasinTwinError.invalid(field, repr(value), "one of " + ", ".join(words))
    return number


def _selection(channels: Channels, start_s: Optional[float], end_s: Optional[float],
               decimation: int) -> runs_pb2.SeriesSelection:
    selection = runs_pb2.SeriesSelection(channels=_channel_list(channels))
    for field, value in (("start_s", start_s), ("end_s", end_s)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise BasinTwinError.invalid(field, repr(value), "a finite time [s]")
    if start_s is not None and end_s is not None and end_s < start_s:
        raise BasinTwinError.invalid("end_s", end_s, f"must not be before start_s = {start_s}")
    if start_s is not None:
        selection.start_time_s = float(start_s)
    if end_s is not None:
        selection.end_time_s = float(end_s)
    if not isinstance(decimation, (int, np.integer)) or isinstance(decimation, bool):
        raise BasinTwinError.invalid("decimation", repr(decimation), "an int in [1, 1000000]")
    selection.decimation = int(decimation)
    return selection


def _fraction_done(record: Union[Run, Batch, Calibration]) -> float:
    """A record's progress as a fraction: runs and batches carry one; a calibration's is
    its engine runs done over the most planned."""
    if isinstance(record, Calibration):
        return record.progress.fraction
    return record.progress


def _read_json_file(path: str, field: str) -> Any:
    try:
        with open(path) as handle:
            return json.load(handle)
    except OSError as error:
        raise BasinTwinError.invalid(field, path, f"cannot read the file "
                                     f"({error.strerror})") from None
    except ValueError as error:
        raise BasinTwinError.invalid(field, path, f"is not valid JSON ({error})") from None


def inline_csv_records(node: Any, folder: Union[str, "os.PathLike[str]"], at: str = "") -> None:
    """Replaces every ``{"csv": PATH}`` record of a calibration spec (in place, at any depth)
    by ``{"csv_text": <the file's text>}``, PATH relative to ``folder`` unless absolute: a
    server reads no client files (docs/calibration.md, "The server job"), and the CLI's
    ``calibrate`` sends the same. A file that cannot be read raises INVALID_ARGUMENT naming
    the spec field (``targets[0].measured.csv``)."""
    if isinstance(node, dict):
        path = node.get("csv")
        if isinstance(path, str):
            where = (at + "." if at else "") + "csv"
            full = path if os.path.isabs(path) else os.path.join(os.fspath(folder), path)
            try:
                with open(full, newline="") as handle:
                    text = handle.read()
            except OSError as error:
                raise BasinTwinError.invalid(where, full, f"cannot read the file "
                                             f"({error.strerror})") from None
            del node["csv"]
            node["csv_text"] = text
        for key, value in node.items():
            inline_csv_records(value, folder, f"{at}.{key}" if at else str(key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            inline_csv_records(value, folder, f"{at}[{i}]")


def _set_phase(spec: Dict[str, Any], phase_deg: float) -> None:
    """psi of a spec: wave.phase_deg in the case schema (docs/cases.md), or a top-level
    phase_deg for specs without a wave object (as the CLI)."""
    if isinstance(spec.get("wave"), dict):
        spec["wave"]["phase_deg"] = phase_deg
    else:
        spec["phase_deg"] = phase_deg


class Client:
    """A connection to a BasinTwin server.

    Args:
        server: ``HOST:PORT`` of the server's gRPC listener; default: the environment's
            ``BASINTWIN_SERVER``, else ``127.0.0.1:50051``.
        token: bearer token, sent as ``authorization: Bearer <token>`` on every call;
            default: ``BASINTWIN_TOKEN``, else the first line of ``BASINTWIN_TOKEN_FILE``,
            else none. A server listening beyond loopback requires it.
        tls_ca: path of a PEM file of the CA that signed the server's certificate; the
            connection then uses TLS. Default: plain.
        timeout: deadline of each request [s]. Waits, downloads and uploads are not cut off
            by it (``wait`` has its own ``timeout``).

    The connection is made lazily and closed by :meth:`close` (or ``with Client() as c:``).
    """

    def __init__(self, server: Optional[str] = None, token: Optional[str] = None,
                 tls_ca: Optional[Union[str, "os.PathLike[str]"]] = None,
                 timeout: float = 30.0):
        server = server if server is not None else os.environ.get("BASINTWIN_SERVER",
                                                                  DEFAULT_SERVER)
        host, _, port = str(server).rpartition(":")
        if not host or not port.isdigit():
            raise BasinTwinError.invalid("server", repr(server), "must be HOST:PORT, e.g. "
                                         "127.0.0.1:50051")
        if not (isinstance(timeout, (int, float)) and timeout > 0 and math.isfinite(timeout)):
            raise BasinTwinError.invalid("timeout", repr(timeout), "must be > 0 s")
        if token is None:
            token = os.environ.get("BASINTWIN_TOKEN") or self._token_from_file()
        self.server = str(server)
        self.timeout = float(timeout)
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        # When the server last answered a call of this client (None: never); wait() counts
        # a server that answered (the submission before it) as heard.
        self._last_answer: Optional[float] = None
        options = [("grpc.max_receive_message_length", _MAX_MESSAGE_BYTES),
                   ("grpc.max_send_message_length", _MAX_MESSAGE_BYTES)]
        if tls_ca is None:
            self._channel = grpc.insecure_channel(self.server, options=options)
        else:
            path = os.fspath(tls_ca)
            try:
                with open(path, "rb") as handle:
                    pem = handle.read()
            except OSError as error:
                raise BasinTwinError.invalid("tls_ca", path, f"cannot read the file "
                                             f"({error.strerror})") from None
            if b"-----BEGIN CERTIFICATE-----" not in pem:
                raise BasinTwinError.invalid("tls_ca", path, "must be a PEM file of CA "
                                             "certificates")
            credentials = grpc.ssl_channel_credentials(root_certificates=pem)
            self._channel = grpc.secure_channel(self.server, credentials, options=options)
        self._runs = runs_pb2_grpc.RunsStub(self._channel)
        self._catalog = catalog_pb2_grpc.CaseCatalogStub(self._channel)
        self._calibrations = calibration_pb2_grpc.CalibrationsStub(self._channel)

    @staticmethod
    def _token_from_file() -> Optional[str]:
        path = os.environ.get("BASINTWIN_TOKEN_FILE")
        if not path:
            return None
        try:
            with open(path) as handle:
                return handle.readline().strip() or None
        except OSError as error:
            raise BasinTwinError.invalid("BASINTWIN_TOKEN_FILE", path,
                                         f"cannot read the file ({error.strerror})") from None

    # -- plumbing ------------------------------------------------------------------------

    def close(self) -> None:
        """Closes the connection (calls in flight are cancelled)."""
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Client(server={self.server!r})"

    def _error(self, error: grpc.RpcError, doing: str,
               timeout_s: Optional[float] = None) -> BasinTwinError:
        return BasinTwinError.from_rpc_error(error, self.server, doing,
                                             timeout_s if timeout_s is not None else self.timeout)

    def _unary(self, method, request, doing: str):
        try:
            response = method(request, timeout=self.timeout, metadata=self._metadata)
        except grpc.RpcError as error:
            raise self._error(error, doing) from None
        self._last_answer = time.monotonic()
        return response

    def _stream(self, method, request, doing: str) -> List:
        """Every message of a server stream (no deadline: a download lasts as long as it needs)."""
        call = method(request, metadata=self._metadata)
        try:
            return list(call)
        except grpc.RpcError as error:
            raise self._error(error, doing) from None
        finally:
            call.cancel()

    # -- the catalogue -------------------------------------------------------------------

    def cases(self) -> List[Case]:
        """Every catalogue case with its derived columns (kp, steepness, ...), in order."""
        response = self._unary(self._catalog.ListCases, catalog_pb2.ListCasesRequest(),
                               "listing the case catalogue")
        return [Case.from_proto(c) for c in response.cases]

    def case(self, name: str) -> Case:
        """One catalogue case with its full spec (``.spec``, a dict: docs/cases.md) and the
        fields the catalogue fixes (``.explicit_spec``: edit this one, the derived fields
        follow)."""
        response = self._unary(self._catalog.GetCase, catalog_pb2.GetCaseRequest(name=name),
                               f"reading case {name}")
        return Case.from_proto(response.summary, response.spec_json,
                               response.explicit_spec_json)

    def validate_case(self, case: CaseLike) -> CaseValidation:
        """Checks a spec (a dict, a ``pathlib.Path`` of a JSON file, or a catalogue name) with
        the engine's case rules without queueing anything: its canonical form (every default
        explicit), name and catalogue row (kp, steepness, ...). A bad spec raises
        BasinTwinError(INVALID_ARGUMENT) naming every bad field in ``fields``."""
        request = catalog_pb2.ValidateCaseRequest(spec_json=json.dumps(self._spec(case, "case")))
        return CaseValidation.from_proto(self._unary(self._catalog.ValidateCase, request,
                                                     "validating the case"))

    def paper_matrix(self) -> List[str]:
        """Names of the catalogue's crest-focused (phase 0) wave cases: the paper's test
        matrix, whose trough twins the server makes when they are submitted as pairs
        (as ``basintwin batch --matrix paper``)."""
        return [c.name for c in self.cases() if c.phase_deg == 0.0 and c.wave_type != "still"]

    def _spec(self, case: CaseLike, field: str) -> Dict[str, Any]:
        """A spec dict from a catalogue name, a spec mapping or the path of a JSON file."""
        if isinstance(case, str):
            spec = self.case(case).spec
        elif isinstance(case, os.PathLike):
            spec = _read_json_file(os.fspath(case), field)
        elif isinstance(case, Mapping):
            spec = json.loads(json.dumps(case))  # a deep copy that is plain JSON
        else:
            raise BasinTwinError.invalid(field, repr(case), "a catalogue case name, a spec "
                                         "dict or the pathlib.Path of a JSON spec file")
        if not isinstance(spec, dict):
            raise BasinTwinError.invalid(field, repr(case), "must be a JSON object")
        return spec

    # -- submitting ----------------------------------------------------------------------

    def submit_run(self, case: CaseLike, phase_deg: Optional[float] = None, *,
                   fresh: bool = False, label: str = "") -> Submission:
        """Queues one run of ``case`` (a catalogue name such as ``"F11"``, a spec dict, or the
        ``pathlib.Path`` of a spec file), optionally at phase psi ``phase_deg`` [deg] in
        [0, 360). An identical spec already run is answered from the stored result unless
        ``fresh``. ``label`` names the batch (default: the case name)."""
        spec = self._spec(case, "case")
        if phase_deg is not None:
            if not (isinstance(phase_deg, (int, float)) and 0.0 <= phase_deg < 360.0):
                raise BasinTwinError.invalid("phase_deg", repr(phase_deg),
                                             "must be in [0, 360) deg")
            _set_phase(spec, float(phase_deg))
        request = runs_pb2.SubmitRunRequest(spec_json=json.dumps(spec), fresh=fresh, label=label)
        return Submission.from_proto(self._unary(self._runs.SubmitRun, request,
                                                 "submitting the run"))

    def submit_pair(self, case: CaseLike, *, four_phase: bool = False, fresh: bool = False,
                    label: str = "") -> Submission:
        """Queues ``case`` with its phase twins: psi = 0 and 180 deg (a crest/trough pair), or
        0, 90, 180 and 270 with ``four_phase``. The server decomposes the group as soon as
        every twin has finished."""
        return self.submit_batch([case], four_phase=four_phase, fresh=fresh, label=label)

    def submit_batch(self, cases: Sequence[CaseLike], *, four_phase: bool = False,
                     fresh: bool = False, label: str = "") -> Submission:
        """Queues several base cases as one batch of pairs (or four-phase sets): group i is
        ``cases[i]`` with its twins. ``client.submit_batch(client.paper_matrix())`` runs the
        paper's whole matrix."""
        if isinstance(cases, (str, Mapping, os.PathLike)) or not len(cases):
            raise BasinTwinError.invalid("cases", repr(cases), "a non-empty list of cases")
        specs = [json.dumps(self._spec(c, f"cases[{i}]")) for i, c in enumerate(cases)]
        request = runs_pb2.SubmitPairRequest(
            base_specs_json=specs, phases_deg=FOUR_PHASES if four_phase else PAIR_PHASES,
            fresh=fresh, label=label)
        what = "the pair" if len(specs) == 1 else f"the batch of {len(specs)} cases"
        return Submission.from_proto(self._unary(self._runs.SubmitPair, request,
                                                 f"submitting {what}"))

    def submit_sweep(self, case: CaseLike, *, steepness: Sequence[float] = (),
                     spreading_deg: Sequence[float] = (), tp_s: Sequence[float] = (),
                     four_phase: bool = False, fresh: bool = False,
                     label: str = "") -> Submission:
        """Queues ``case`` over the Cartesian product of the non-empty lists, one pair (or
        four-phase set) per combination: ``steepness`` factors on the focus amplitude A
        (> 0), ``spreading_deg`` sigma_theta [deg] in [0, 90], ``tp_s`` peak periods [s] (> 0)."""
        lists = {}
        for field, values in (("steepness", steepness), ("spreading_deg", spreading_deg),
                              ("tp_s", tp_s)):
            try:
                lists[field] = [float(v) for v in values]
            except (TypeError, ValueError):
                raise BasinTwinError.invalid(field, repr(values), "a list of numbers") from None
        request = runs_pb2.SubmitSweepRequest(
            base_spec_json=json.dumps(self._spec(case, "case")),
            steepness_scales=lists["steepness"], spreading_deg=lists["spreading_deg"],
            tp_s=lists["tp_s"], phases_deg=FOUR_PHASES if four_phase else PAIR_PHASES,
            fresh=fresh, label=label)
        return Submission.from_proto(self._unary(self._runs.SubmitSweep, request,
                                                 "submitting the sweep"))

    # -- records ---------------------------------------------------------------------------

    def run(self, run: RunLike) -> Run:
        run_id = _id_of(run, "run")
        return Run.from_proto(self._unary(self._runs.GetRun, runs_pb2.GetRunRequest(run_id=run_id),
                                          f"reading run {run_id}"))

    def batch(self, batch: BatchLike) -> Batch:
        batch_id = _id_of(batch, "batch")
        return Batch.from_proto(self._unary(self._runs.GetBatch,
                                            runs_pb2.GetBatchRequest(batch_id=batch_id),
                                            f"reading batch {batch_id}"))

    def runs(self, *, state: Optional[str] = None, batch: Optional[BatchLike] = None,
             case: Optional[str] = None, newest_first: bool = False,
             limit: Optional[int] = None, before: Optional[RunLike] = None) -> List[Run]:
        """Runs in submission order (``newest_first``: the newest first), filtered by state
        ("running", ...), batch and case name; ``before``: only runs with a smaller id;
        ``limit``: the first ``limit`` runs of that order. The server pages (ListRuns with
        order and before_id), so ``runs(newest_first=True, limit=50)`` reads one page."""
        request = runs_pb2.ListRunsRequest(
            state=_enum_value(runs_pb2.RunState, "RUN_STATE_", state, "state", RUN_STATES),
            batch_id=_id_of(batch, "batch") if batch is not None else 0,
            case_name=case or "",
            order=runs_pb2.LIST_ORDER_NEWEST_FIRST if newest_first else runs_pb2.LIST_ORDER_OLDEST_FIRST,
            before_id=_id_of(before, "before") if before is not None else 0)
        return [Run.from_proto(r) for r in
                self._pages(self._runs.ListRuns, request, "runs", limit, "listing runs")]

    def batches(self, *, state: Optional[str] = None, kind: Optional[str] = None,
                newest_first: bool = False, limit: Optional[int] = None,
                before: Optional[BatchLike] = None) -> List[Batch]:
        """Batches in submission order (or newest first), filtered by state and kind
        ("pair", ...), ``before`` and ``limit`` as for runs()."""
        request = runs_pb2.ListBatchesRequest(
            state=_enum_value(runs_pb2.RunState, "RUN_STATE_", state, "state", RUN_STATES),
            kind=_enum_value(runs_pb2.BatchKind, "BATCH_KIND_", kind, "kind", BATCH_KINDS),
            order=runs_pb2.LIST_ORDER_NEWEST_FIRST if newest_first else runs_pb2.LIST_ORDER_OLDEST_FIRST,
            before_id=_id_of(before, "before") if before is not None else 0)
        return [Batch.from_proto(b) for b in
                self._pages(self._runs.ListBatches, request, "batches", limit, "listing batches")]

    def _pages(self, method, request, field: str, limit: Optional[int], what: str) -> list:
        if limit is not None and not (isinstance(limit, int) and not isinstance(limit, bool)
                                      and limit >= 1):
            raise BasinTwinError.invalid("limit", repr(limit), "a whole number >= 1")
        items: list = []
        while True:
            request.page_size = 1000 if limit is None else min(1000, limit - len(items))
            response = self._unary(method, request, what)
            items += list(getattr(response, field))
            if not response.next_page_token or (limit is not None and len(items) >= limit):
                return items
            request.page_token = response.next_page_token

    def cancel(self, target: Union[Run, Batch, Submission, Calibration, None] = None, *,
               run: Optional[int] = None, batch: Optional[int] = None,
               calibration: Optional[int] = None) -> Union[Run, Batch, Calibration]:
        """Cancels a queued or running run, every active member of a batch, or a queued or
        running calibration; returns the record after the cancel. FAILED_PRECONDITION when
        the run (or calibration) already ended."""
        kind, ident = self._target(target, run, batch, "cancel", calibration)
        if kind == "calibration":
            return Calibration.from_proto(self._unary(
                self._calibrations.Cancel, calibration_pb2.CancelCalibrationRequest(id=ident),
                f"cancelling calibration {ident}"))
        if kind == "run":
            return Run.from_proto(self._unary(self._runs.CancelRun,
                                              runs_pb2.CancelRunRequest(run_id=ident),
                                              f"cancelling run {ident}"))
        return Batch.from_proto(self._unary(self._runs.CancelBatch,
                                            runs_pb2.CancelBatchRequest(batch_id=ident),
                                            f"cancelling batch {ident}"))

    @staticmethod
    def _target(target, run, batch, verb: str, calibration=None):
        given = [x is not None for x in (target, run, batch, calibration)]
        if sum(given) != 1:
            raise BasinTwinError.invalid("target", repr(target), f"{verb} one thing: a Run, "
                                         "Batch, Submission, Upload or Calibration, or run=ID, "
                                         "batch=ID or calibration=ID")
        if run is not None:
            return "run", _id_of(run, "run")
        if batch is not None:
            return "batch", _id_of(batch, "batch")
        if calibration is not None:
            return "calibration", _id_of(calibration, "calibration")
        if isinstance(target, Calibration):
            return "calibration", target.id
        if isinstance(target, Run):
            return "run", target.id
        if isinstance(target, Batch):
            return "batch", target.id
        if isinstance(target, (Submission, Upload)):
            return "batch", target.batch.id
        raise BasinTwinError.invalid("target", repr(target), "a Run, Batch, Submission, Upload "
                                     "or Calibration; for a bare id say run=ID, batch=ID or "
                                     "calibration=ID")

    # -- calibrations ------------------------------------------------------------------------

    def calibrate(self, spec: SpecLike, *, label: str = "") -> Calibration:
        """Submits a calibration (docs/calibration.md: a floater's parameters fitted with
        Ceres to records and features, run by the server in the background) and returns its
        QUEUED record; ``wait(calibration)`` follows it, ``calibration(c)`` has its result.

        ``spec`` is a spec dict or the ``pathlib.Path`` of a JSON spec file. Every
        ``{"csv": PATH}`` record in it is read here and sent inline (PATH relative to the spec
        file's folder; for a dict, to the working directory), as the CLI's ``calibrate``
        does: the server reads no client files. A bad spec raises INVALID_ARGUMENT naming
        the spec field (``spec_json: parameters[0].path = ...``)."""
        if isinstance(spec, os.PathLike):
            path = os.fspath(spec)
            document = _read_json_file(path, "spec")
            folder = os.path.dirname(os.path.abspath(path))
        elif isinstance(spec, Mapping):
            document = json.loads(json.dumps(spec))  # a deep copy that is plain JSON
            folder = os.getcwd()
        else:
            raise BasinTwinError.invalid("spec", repr(spec), "a calibration spec dict or the "
                                         "pathlib.Path of a JSON spec file")
        if not isinstance(document, dict):
            raise BasinTwinError.invalid("spec", repr(spec), "must be a JSON object")
        inline_csv_records(document, folder)
        request = calibration_pb2.SubmitCalibrationRequest(spec_json=json.dumps(document),
                                                           label=label)
        return Calibration.from_proto(self._unary(self._calibrations.Submit, request,
                                                  "submitting the calibration"))

    def calibration(self, calibration: CalibrationLike, *, details: bool = True) -> Calibration:
        """The current record of a calibration (an id or a record). With ``details`` (the
        default) also the spec as checked and, once the fit ended with a result, ``result``,
        ``history``, the fitted ``floater`` definition and the targets' ``curves``."""
        ident = _id_of(calibration, "calibration")
        request = calibration_pb2.GetCalibrationRequest(id=ident, details=bool(details))
        return Calibration.from_proto(self._unary(self._calibrations.Get, request,
                                                  f"reading calibration {ident}"))

    def calibrations(self, *, state: Optional[str] = None,
                     limit: Optional[int] = None) -> List[Calibration]:
        """Calibrations in submission order, without details, filtered by ``state``
        ("queued", "running", ...); ``limit`` the first N."""
        request = calibration_pb2.ListCalibrationsRequest(
            state=_enum_value(runs_pb2.RunState, "RUN_STATE_", state, "state", RUN_STATES))
        return [Calibration.from_proto(c)
                for c in self._pages(self._calibrations.List, request, "calibrations", limit,
                                     "listing calibrations")]

    # -- waiting ---------------------------------------------------------------------------

    def wait(self, target: Union[Run, Batch, Submission, Upload, Calibration, None] = None, *,
             run: Optional[int] = None, batch: Optional[int] = None,
             calibration: Optional[int] = None,
             progress: Optional[Callable[[Union[Run, Batch, Calibration]], None]] = None,
             timeout: Optional[float] = None,
             reconnect: float = 120.0) -> Union[Run, Batch, Calibration]:
        """Follows a run, a batch or a calibration to its final state and returns its final
        record (its ``state`` says how it ended: "succeeded", "failed" or "cancelled";
        nothing is raised for a failed run).

        ``target`` is a Run, a Batch, a Submission or an Upload (whose batch is followed), or
        a Calibration, or give ``run=ID`` / ``batch=ID`` / ``calibration=ID``.
        ``progress(record)`` is called with the current record at once and then at every
        change of state or progress (the server's WatchRun / WatchBatch / Calibrations.Watch
        streams; a slow callback sees the latest snapshot, not a backlog; a calibration's
        record changes every iteration and at most twice a second between). ``timeout`` [s] bounds the whole wait (default: none): past it,
        BasinTwinError(DEADLINE_EXCEEDED). A pair batch is "succeeded" once its
        decomposition is stored.

        When the server goes away before the end (a restart drains the stream; a crash
        breaks it), the watch is opened again with a growing pause (0.25 s doubling to 4 s)
        for up to ``reconnect`` seconds since the server was last heard (0: raise
        UNAVAILABLE at once); the restarted server queues interrupted runs again. A server
        never heard by this client (no answered call, no update in this wait) is not waited
        for; one that answered the submission is, even if it goes away before the first
        update.
        """
        kind, ident = self._target(target, run, batch, "wait for", calibration)
        if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
            raise BasinTwinError.invalid("timeout", repr(timeout), "must be > 0 s or None")
        if not (isinstance(reconnect, (int, float)) and reconnect >= 0):
            raise BasinTwinError.invalid("reconnect", repr(reconnect), "must be >= 0 s")
        convert: Callable[[Any], Union[Run, Batch, Calibration]] = {
            "run": Run.from_proto, "batch": Batch.from_proto,
            "calibration": Calibration.from_proto}[kind]
        deadline = None if timeout is None else time.monotonic() + timeout
        last: Optional[Union[Run, Batch]] = None
        answered_before = self._last_answer is not None
        heard = self._last_answer if self._last_answer is not None else time.monotonic()
        pause = 0.25
        while True:
            remaining = None if deadline is None else max(deadline - time.monotonic(), 1e-3)
            if kind == "run":
                call = self._runs.WatchRun(runs_pb2.WatchRunRequest(run_id=ident),
                                           timeout=remaining, metadata=self._metadata)
            elif kind == "calibration":
                call = self._calibrations.Watch(
                    calibration_pb2.WatchCalibrationRequest(id=ident), timeout=remaining,
                    metadata=self._metadata)
            else:
                call = self._runs.WatchBatch(runs_pb2.WatchBatchRequest(batch_id=ident),
                                             timeout=remaining, metadata=self._metadata)
            failure: Optional[grpc.RpcError] = None
            try:
                for message in call:
                    last = convert(message)
                    heard = time.monotonic()
                    pause = 0.25
                    if progress is not None:
                        progress(last)
            except grpc.RpcError as error:
                if error.code() == grpc.StatusCode.DEADLINE_EXCEEDED:
                    where = (f" (last seen: {last.state}, {100 * _fraction_done(last):.0f} %)"
                             if last is not None else "")
                    raise BasinTwinError(grpc.StatusCode.DEADLINE_EXCEEDED,
                                         f"{kind} {ident} did not finish within {timeout:g} s{where}.",
                                         details=error.details() or "") from None
                failure = error
            finally:
                call.cancel()
            if last is not None and last.done:
                return last
            went_away = failure is None or failure.code() == grpc.StatusCode.UNAVAILABLE
            out_of_time = deadline is not None and time.monotonic() + pause > deadline
            if (not went_away or (last is None and not answered_before) or out_of_time
                    or time.monotonic() - heard > reconnect):
                if failure is not None:
                    raise self._error(failure, f"waiting for {kind} {ident}") from None
                state = last.state if last is not None else "unknown"
                raise BasinTwinError(grpc.StatusCode.UNAVAILABLE,
                                     f"the server at {self.server} ended the watch of {kind} {ident} "
                                     f"before it finished (state {state}) and did not come back "
                                     f"within {reconnect:g} s.")
            time.sleep(pause)
            pause = min(pause * 2, 4.0)

    # -- results ---------------------------------------------------------------------------

    def channels(self, run: RunLike) -> List[Channel]:
        """The stored channels of a SUCCEEDED run (FAILED_PRECONDITION before)."""
        run_id = _id_of(run, "run")
        response = self._unary(self._runs.ListChannels, runs_pb2.ListChannelsRequest(run_id=run_id),
                               f"listing the channels of run {run_id}")
        return [Channel.from_proto(c) for c in response.channels]

    def stream_series(self, run: RunLike, channels: Channels = None, *,
                      start_s: Optional[float] = None, end_s: Optional[float] = None,
                      decimation: int = 1) -> List[Series]:
        """A run's channels as Series objects (each with its own start time and step), in
        the server's order. ``channels``: names (default: all); ``start_s``/``end_s`` a
        time window [s]; ``decimation`` keeps every n-th sample."""
        run_id = _id_of(run, "run")
        request = runs_pb2.StreamSeriesRequest(
            run_id=run_id, selection=_selection(channels, start_s, end_s, decimation))
        return assemble_chunks(self._stream(self._runs.StreamSeries, request,
                                            f"downloading the series of run {run_id}"))

    def series(self, run: RunLike, channels: Channels = None, *, start_s: Optional[float] = None,
               end_s: Optional[float] = None, decimation: int = 1, as_frame: bool = False):
        """A run's time series as ``{"time": t [s], channel: values, ...}`` of float64 numpy
        arrays (the numbers the server stored, exactly), or with ``as_frame`` a pandas
        DataFrame indexed by time. The channels must share one time grid (a run's do)."""
        data = series_dict(self.stream_series(run, channels, start_s=start_s, end_s=end_s,
                                              decimation=decimation))
        return to_dataframe(data) if as_frame else data

    def decomposition(self, batch: BatchLike, group: int = 0) -> Decomposition:
        """State, members, summary (a dict) and part list of one group's decomposition; a
        failed analysis comes back as a record with state "failed" and its ``error`` (and no
        parts). FAILED_PRECONDITION while a member is unfinished or failed, or while the
        decomposition is being computed."""
        batch_id = _id_of(batch, "batch")
        request = runs_pb2.GetDecompositionRequest(batch_id=batch_id, group_index=group)
        return Decomposition.from_proto(self._unary(
            self._runs.GetDecomposition, request,
            f"reading the decomposition of batch {batch_id} group {group}"))

    def summary(self, batch: BatchLike, group: int = 0) -> Dict[str, Any]:
        """The server's summary of a decomposition (its typed ``summary`` as a dict, in the
        shape of the stored summary; records.summary_dict): per channel the
        peak of each part, its time and ratio to the odd peak, the free superharmonic
        packet's arrival; the filter; the members."""
        return self.decomposition(batch, group).summary

    def stream_decomposition(self, batch: BatchLike, group: int = 0, channels: Channels = None,
                             *, start_s: Optional[float] = None, end_s: Optional[float] = None,
                             decimation: int = 1) -> List[Series]:
        """The parts' series as Series objects. ``channels`` take part names ("surge.odd")
        or bare channels ("surge": every part of it), as the CLI's --channels."""
        batch_id = _id_of(batch, "batch")
        names = _channel_list(channels)
        if names:
            names = self._expand_parts(names, self.decomposition(batch_id, group))
        request = runs_pb2.StreamDecompositionRequest(
            batch_id=batch_id, group_index=group,
            selection=_selection(names, start_s, end_s, decimation))
        return assemble_chunks(self._stream(
            self._runs.StreamDecomposition, request,
            f"downloading the decomposition of batch {batch_id} group {group}"))

    def decomposition_series(self, batch: BatchLike, group: int = 0, channels: Channels = None,
                             *, start_s: Optional[float] = None, end_s: Optional[float] = None,
                             decimation: int = 1, as_frame: bool = False):
        """The parts as ``{"time": t, "surge.odd": ..., "surge.even_sub": ..., ...}`` (or a
        DataFrame with ``as_frame``)."""
        data = series_dict(self.stream_decomposition(batch, group, channels, start_s=start_s,
                                                     end_s=end_s, decimation=decimation))
        return to_dataframe(data) if as_frame else data

    def spectra(self, run: RunLike, channels: Channels = None, *,
                max_frequency_hz: Optional[float] = None) -> Dict[str, Spectrum]:
        """Amplitude spectra of a SUCCEEDED run's channels (default: all), computed by the
        server over the whole record with a rectangular window, as ``{channel: Spectrum}``
        in the server's order. ``max_frequency_hz`` keeps bins up to that frequency
        (default: up to Nyquist; the server caps a response at 32768 bins per spectrum)."""
        run_id = _id_of(run, "run")
        request = runs_pb2.GetSpectraRequest(
            run_id=run_id, channels=_channel_list(channels),
            max_frequency_hz=self._max_frequency(max_frequency_hz))
        return self._spectra(request, f"computing the spectra of run {run_id}")

    def decomposition_spectra(self, batch: BatchLike, group: int = 0, channels: Channels = None,
                              *, max_frequency_hz: Optional[float] = None) -> Dict[str, Spectrum]:
        """Amplitude spectra of a decomposition's parts; ``channels`` take part names or bare
        channels (every part of them), as :meth:`decomposition_series`."""
        batch_id = _id_of(batch, "batch")
        names = _channel_list(channels)
        if names:
            names = self._expand_parts(names, self.decomposition(batch_id, group))
        request = runs_pb2.GetSpectraRequest(
            batch_id=batch_id, group_index=group, channels=names,
            max_frequency_hz=self._max_frequency(max_frequency_hz))
        return self._spectra(request, f"computing the spectra of batch {batch_id} group {group}")

    def compare(self, run_a: RunLike, run_b: RunLike, channels: Channels = None, *,
                from_s: Optional[float] = None, to_s: Optional[float] = None,
                as_frame: bool = False):
        """Compares run B with run A, the reference (e.g. a simulation against the basin
        record uploaded as A), channel by channel, computed by the server (CompareRuns):
        ``{channel: Comparison}`` with NRMSE, correlation, peak ratio, RMS difference and the
        lag of the best cross-correlation, or with ``as_frame`` a DataFrame, one row per
        channel. Over the runs' common time span, narrowed to [``from_s``, ``to_s``] [s],
        on A's grid with B interpolated linearly (runs on one grid compare sample for
        sample). ``channels``: default every channel both runs have."""
        id_a, id_b = _id_of(run_a, "run_a"), _id_of(run_b, "run_b")
        request = runs_pb2.CompareRunsRequest(run_a=id_a, run_b=id_b,
                                              channels=_channel_list(channels))
        for field, value in (("from_s", from_s), ("to_s", to_s)):
            if value is not None and not (isinstance(value, (int, float))
                                          and math.isfinite(value)):
                raise BasinTwinError.invalid(field, repr(value), "a finite time [s]")
        if from_s is not None and to_s is not None and not to_s > from_s:
            raise BasinTwinError.invalid("to_s", to_s, f"must be after from_s = {from_s}")
        if from_s is not None:
            request.from_s = float(from_s)
        if to_s is not None:
            request.to_s = float(to_s)
        response = self._unary(self._runs.CompareRuns, request,
                               f"comparing run {id_b} with run {id_a}")
        comparisons = {c.channel: Comparison.from_proto(c) for c in response.comparisons}
        if not as_frame:
            return comparisons
        try:
            import pandas as pd
        except ImportError as error:
            raise ImportError("basintwin: DataFrames need pandas (Debian: apt-get install "
                              "python3-pandas)") from error
        rows = [dataclasses.asdict(c) for c in comparisons.values()]
        return pd.DataFrame(rows).set_index("channel") if rows else pd.DataFrame()

    @staticmethod
    def _max_frequency(value: Optional[float]) -> float:
        if value is None:
            return 0.0
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise BasinTwinError.invalid("max_frequency_hz", repr(value), "must be > 0 Hz (or "
                                         "None for every bin up to Nyquist)")
        return float(value)

    def _spectra(self, request, doing: str) -> Dict[str, Spectrum]:
        response = self._unary(self._runs.GetSpectra, request, doing)
        return {s.channel: Spectrum.from_proto(s) for s in response.spectra}

    @staticmethod
    def _expand_parts(names: List[str], decomposition: Decomposition) -> List[str]:
        selected: List[str] = []
        for name in names:
            matches = [p for p in decomposition.part_names
                       if p == name or p.startswith(name + ".")]
            if not matches:
                raise BasinTwinError(
                    grpc.StatusCode.NOT_FOUND,
                    f"channels = '{name}': the decomposition of batch {decomposition.batch_id} "
                    f"group {decomposition.group_index} has no such part; it has "
                    f"{', '.join(decomposition.part_names) or 'none'}.", "channels")
            selected += [m for m in matches if m not in selected]
        return selected

    # -- uploads ---------------------------------------------------------------------------

    def upload(self, data: Mapping[str, Any], phase_deg: float, label: str, *,
               time: Optional[Sequence[float]] = None, start_time_s: Optional[float] = None,
               dt_s: Optional[float] = None, pair_with: Optional[RunLike] = None,
               kind: str = "pair", units: Optional[Mapping[str, str]] = None,
               metadata: Optional[Mapping[str, Any]] = None) -> Upload:
        """Uploads a measured record as a run (MEASURED) that pairs and decomposes like a
        simulation.

        ``data`` maps channel names (docs/conventions.md: "eta.WG9", "surge", ...) to equally long
        arrays of samples; the time grid comes from a ``"time"`` entry of ``data`` (a
        series dict as :meth:`series` returns it), from ``time=``, or from
        ``start_time_s`` and ``dt_s`` [s]. Times must be uniform (every step within 1e-6
        of the mean step). ``phase_deg`` is psi of the record, ``label`` the measured
        case's name. A first record starts a new batch of ``kind`` ("pair" by default, so
        its twin can join; "single" or "four_phase"); ``pair_with=<run>`` joins the batch
        and group of an uploaded run instead. ``units`` override the units the client
        derives from the channel names; ``metadata`` (a dict) is stored with the record.
        Samples travel in chunks of 8192 (client streaming).
        """
        if not isinstance(label, str) or not label:
            raise BasinTwinError.invalid("label", repr(label), "must name the measured case")
        if not (isinstance(phase_deg, (int, float)) and 0.0 <= phase_deg < 360.0):
            raise BasinTwinError.invalid("phase_deg", repr(phase_deg), "must be in [0, 360) deg")
        channels = {name: values for name, values in data.items() if name != "time"}
        if not channels:
            raise BasinTwinError.invalid("data", repr(sorted(data)), "needs at least one channel "
                                         "besides time")
        arrays: Dict[str, np.ndarray] = {}
        for name, values in channels.items():
            array = np.asarray(values, dtype=np.float64)
            if array.ndim != 1 or len(array) == 0:
                raise BasinTwinError.invalid(f"data['{name}']", f"shape {array.shape}",
                                             "a non-empty 1-D array of samples")
            arrays[name] = array
        lengths = {len(a) for a in arrays.values()}
        if len(lengths) != 1:
            raise BasinTwinError.invalid("data", {n: len(a) for n, a in arrays.items()},
                                         "every channel needs the same number of samples")
        samples = lengths.pop()
        grids = [g for g in ("data['time']" if "time" in data else None,
                             "time" if time is not None else None,
                             "dt_s" if dt_s is not None else None) if g]
        if len(grids) != 1:
            raise BasinTwinError.invalid("time", ", ".join(grids) or "none",
                                         "give the time grid once: data['time'], time= or "
                                         "start_time_s= and dt_s=")
        if dt_s is not None:
            if not (isinstance(dt_s, (int, float)) and dt_s > 0 and math.isfinite(dt_s)):
                raise BasinTwinError.invalid("dt_s", repr(dt_s), "must be > 0 s")
            start = 0.0 if start_time_s is None else float(start_time_s)
            step = float(dt_s)
        else:
            field = grids[0]
            t = np.asarray(data["time"] if field == "data['time']" else time, dtype=np.float64)
            if len(t) != samples:
                raise BasinTwinError.invalid(field, f"{len(t)} samples",
                                             f"must have as many as the channels ({samples})")
            start, step = uniform_grid(t, field)
        if start_time_s is not None and dt_s is None:
            raise BasinTwinError.invalid("start_time_s", start_time_s, "goes with dt_s (the "
                                         "time array already gives the start)")
        if not math.isfinite(start):
            raise BasinTwinError.invalid("start_time_s", start, "must be a finite time [s]")

        meta = runs_pb2.UploadMetadata(case_name=label, phase_deg=float(phase_deg),
                                       metadata_json=json.dumps(dict(metadata or {})))
        if pair_with is not None:
            partner = self.run(pair_with)
            meta.batch_id = partner.batch_id
            meta.group_index = partner.group_index
        else:
            meta.new_batch_kind = _enum_value(runs_pb2.BatchKind, "BATCH_KIND_", kind, "kind",
                                              ("single", "pair", "four_phase"))
            if meta.new_batch_kind == runs_pb2.BATCH_KIND_SWEEP:
                raise BasinTwinError.invalid("kind", repr(kind), "one of single, pair, four_phase")
        for name in arrays:
            meta.channels.add(name=name, start_time_s=start, dt_s=step, sample_count=samples)
            unit = (units or {}).get(name) or unit_of(name)
            if unit:
                meta.units[name] = unit

        def chunks() -> Iterator[runs_pb2.UploadChunk]:
            yield runs_pb2.UploadChunk(metadata=meta)
            for name, array in arrays.items():
                for begin in range(0, samples, UPLOAD_CHUNK_SAMPLES):
                    part = array[begin:begin + UPLOAD_CHUNK_SAMPLES]
                    yield runs_pb2.UploadChunk(
                        data=runs_pb2.UploadData(channel=name, values=part.tolist()))

        try:
            response = self._runs.UploadMeasuredRun(chunks(), metadata=self._metadata)
        except grpc.RpcError as error:
            raise self._error(error, f"uploading {label}") from None
        return Upload.from_proto(response)

    def upload_csv(self, path: Union[str, "os.PathLike[str]"], phase_deg: float, label: str,
                   **options) -> Upload:
        """Uploads a CSV record (``time`` [s] first, one column per channel; the format of
        the CLI's ``series`` export and of ``basintwin upload``). Options as :meth:`upload`;
        the file's name is stored in the metadata as ``source_file``."""
        data = read_csv(path)
        metadata = dict(options.pop("metadata", None) or {})
        metadata.setdefault("source_file", os.fspath(path))
        return self.upload(data, phase_deg, label, metadata=metadata, **options)
