"""Plain Python records of what the server returns: runs, batches, cases, channels,
decompositions. Field names and meanings are those of proto/basintwin/v1/*.proto and of the
CLI's stable JSON (docs/cli.md): enums as lowercase words ("succeeded", "pair"), JSON text
fields parsed (``spec_json`` -> ``spec``), the typed decomposition summary as a dict
(``summary``), times of day in Unix milliseconds (0 when not reached)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from basintwin._generated import calibration_pb2, catalog_pb2, runs_pb2

__all__ = [
    "Run", "Batch", "Case", "Channel", "Decomposition", "Submission", "Upload", "Spectrum",
    "CaseValidation", "Comparison", "Calibration", "CalibrationProgress", "summary_dict",
    "RUN_STATES", "FINAL_STATES", "BATCH_KINDS",
]

# Lowercase names of the proto enums, without their prefix: RUN_STATE_SUCCEEDED -> succeeded.
RUN_STATES = ("queued", "running", "succeeded", "failed", "cancelled")
FINAL_STATES = frozenset({"succeeded", "failed", "cancelled"})
BATCH_KINDS = ("single", "pair", "four_phase", "sweep")


def _enum_word(enum_type, value: int, prefix: str) -> str:
    name = enum_type.Name(value)
    return name[len(prefix):].lower() if name.startswith(prefix) else name.lower()


def _parse_json(text: str) -> Any:
    if not text:
        return {}
    try:
        return json.loads(text)
    except ValueError:
        return text


@dataclass(frozen=True)
class Run:
    """One simulation or one uploaded measurement (``basintwin.v1.Run``)."""
    id: int
    batch_id: int
    group_index: int
    case_name: str
    phase_deg: float  # psi [deg]: 0 crest-focused, 180 trough-focused
    source: str  # "simulated" or "measured"
    state: str  # one of RUN_STATES
    progress: float  # fraction of simulated time done [-]
    error: str
    spec: Any = field(repr=False)  # the canonical spec (dict); for uploads, their metadata
    spec_hash: str
    engine_version: str
    created_at_unix_ms: int
    started_at_unix_ms: int
    finished_at_unix_ms: int
    reused_from_run_id: int  # > 0: answered from this earlier run's stored result
    attempts: int = 0  # times the run was started (more than 1 after a lost worker lease)
    worker: str = ""  # the worker that holds or last held its lease ("host pid 1234")
    executor_job: str = ""  # the run backend's job id (a Slurm job id), "" when none
    # 1 when stored, 1 more with every change: of two records of one run the larger is the
    # later (0 from a server before it).
    version: int = 0

    @property
    def done(self) -> bool:
        """True once the run is SUCCEEDED, FAILED or CANCELLED."""
        return self.state in FINAL_STATES

    @classmethod
    def from_proto(cls, m: runs_pb2.Run) -> "Run":
        return cls(
            id=m.id, batch_id=m.batch_id, group_index=m.group_index, case_name=m.case_name,
            phase_deg=m.phase_deg,
            source=_enum_word(runs_pb2.RunSource, m.source, "RUN_SOURCE_"),
            state=_enum_word(runs_pb2.RunState, m.state, "RUN_STATE_"),
            progress=m.progress, error=m.error, spec=_parse_json(m.spec_json),
            spec_hash=m.spec_hash, engine_version=m.engine_version,
            created_at_unix_ms=m.created_at_unix_ms, started_at_unix_ms=m.started_at_unix_ms,
            finished_at_unix_ms=m.finished_at_unix_ms, reused_from_run_id=m.reused_from_run_id,
            attempts=m.attempts, worker=m.worker, executor_job=m.executor_job,
            version=m.version)


@dataclass(frozen=True)
class Batch:
    """A group of runs: a single run, pairs, four-phase sets or a sweep (``basintwin.v1.Batch``)."""
    id: int
    kind: str  # one of BATCH_KINDS
    label: str
    phases_deg: List[float]
    group_count: int
    state: str  # one of RUN_STATES; a pair is "succeeded" once its decomposition is stored
    progress: float
    created_at_unix_ms: int
    finished_at_unix_ms: int
    run_ids: List[int]  # in (group, phase) order
    request: Any = field(repr=False)  # the submission that made the batch (dict)

    @property
    def done(self) -> bool:
        return self.state in FINAL_STATES

    @classmethod
    def from_proto(cls, m: runs_pb2.Batch) -> "Batch":
        return cls(
            id=m.id, kind=_enum_word(runs_pb2.BatchKind, m.kind, "BATCH_KIND_"), label=m.label,
            phases_deg=list(m.phases_deg), group_count=m.group_count,
            state=_enum_word(runs_pb2.RunState, m.state, "RUN_STATE_"), progress=m.progress,
            created_at_unix_ms=m.created_at_unix_ms, finished_at_unix_ms=m.finished_at_unix_ms,
            run_ids=list(m.run_ids), request=_parse_json(m.request_json))


@dataclass(frozen=True)
class Channel:
    """A stored channel without its samples: sample i is at start_time_s + i * dt_s."""
    name: str
    start_time_s: float
    dt_s: float
    sample_count: int
    checksum: str  # FNV-1a 64 of the float64 little-endian samples, 16 hex digits

    @classmethod
    def from_proto(cls, m: runs_pb2.ChannelInfo) -> "Channel":
        return cls(m.name, m.start_time_s, m.dt_s, m.sample_count, m.checksum)


@dataclass(frozen=True)
class Case:
    """A catalogue row (``basintwin.v1.CaseSummary``); ``spec`` only from ``Client.case``."""
    name: str
    family: str
    wave_type: str  # "focused", "regular" or "still"
    hs_m: float
    eta_peak_m: float  # linear focus amplitude A [m]
    tp_s: float
    phase_deg: float
    spreading_deg: float
    kp_deep_rad_per_m: float
    kp_finite_rad_per_m: float
    kp_eta_peak: float
    kp_h: float
    steepness: float  # Hs / Lp [-]
    depth_m: float
    focus_time_s: float
    spec: Optional[Dict[str, Any]] = field(default=None, repr=False)
    # Only the fields the catalogue fixes (from ``case()``; None from older servers): the spec
    # to edit, whose derived fields (band, component count, directions) follow the edits.
    explicit_spec: Optional[Dict[str, Any]] = field(default=None, repr=False)

    @classmethod
    def from_proto(cls, m: catalog_pb2.CaseSummary, spec_json: str = "",
                   explicit_spec_json: str = "") -> "Case":
        return cls(
            name=m.name, family=m.family, wave_type=m.wave_type, hs_m=m.hs_m,
            eta_peak_m=m.eta_peak_m, tp_s=m.tp_s, phase_deg=m.phase_deg,
            spreading_deg=m.spreading_deg, kp_deep_rad_per_m=m.kp_deep_rad_per_m,
            kp_finite_rad_per_m=m.kp_finite_rad_per_m, kp_eta_peak=m.kp_eta_peak, kp_h=m.kp_h,
            steepness=m.steepness, depth_m=m.depth_m, focus_time_s=m.focus_time_s,
            spec=_parse_json(spec_json) if spec_json else None,
            explicit_spec=_parse_json(explicit_spec_json) if explicit_spec_json else None)


def _number(value: float) -> Optional[float]:
    """JSON's summary has no NaN: None stands for it (and for absent numbers)."""
    return value if math.isfinite(value) else None


def summary_dict(m: runs_pb2.DecompositionSummary) -> Dict[str, Any]:
    """The server's typed summary (``basintwin.v1.DecompositionSummary``) as the dict of the
    stored summary's shape (snake_case keys, ``parts`` by name, ``None`` for a part with no
    peak and for NaN or absent numbers): the dict ``summary_json`` parsed gives, so code
    written against it keeps working."""
    def optional(message, name: str) -> Optional[float]:
        return _number(getattr(message, name)) if message.HasField(name) else None

    channels = []
    for c in m.channels:
        channel: Dict[str, Any] = {
            "channel": c.channel, "complete": c.complete, "baseline": _number(c.baseline),
            "negligible": c.negligible, "unit": c.unit}
        if not c.complete:
            channel["message"] = c.message
        channel["nans"] = [{"member": n.member, "count": n.count, "first_index": n.first_index,
                            "first_time_s": _number(n.first_time_s)} for n in c.nans]
        channel["parts"] = {
            p.part: ({"peak": _number(p.peak), "reference": _number(p.reference),
                      "value_at_peak": _number(p.value_at_peak), "time_s": _number(p.time_s),
                      "ratio_to_odd": optional(p, "ratio_to_odd"), "nan_count": p.nan_count}
                     if p.valid else None)
            for p in c.parts}
        f = c.free_superharmonic_packet
        channel["free_superharmonic_packet"] = {
            "found": f.found, "arrival_time_s": optional(f, "arrival_time_s"),
            "envelope_peak": optional(f, "envelope_peak"),
            "group_time_s": _number(f.group_time_s),
            "delay_after_group_s": optional(f, "delay_after_group_s")}
        channels.append(channel)
    f = m.filter
    return {
        "four_phase": m.four_phase, "dt_s": _number(m.dt_s), "samples": m.samples,
        "start_time_s": _number(m.start_time_s),
        "filter": {"cutoff_hz": _number(f.cutoff_hz),
                   "transition_width_hz": _number(f.transition_width_hz),
                   "peak_frequency_hz": _number(f.peak_frequency_hz),
                   "peak_frequency_source": f.peak_frequency_source, "kind": f.kind},
        "members": [{"name": x.name, "start_time_s": _number(x.start_time_s),
                     "samples": x.samples, "trimmed_start": x.trimmed_start,
                     "trimmed_end": x.trimmed_end} for x in m.members],
        "channels": channels,
        "skipped_channels": list(m.skipped_channels),
    }


def _decomposition_summary(m: runs_pb2.Decomposition) -> Dict[str, Any]:
    if m.summary.channels:
        return summary_dict(m.summary)
    # A server whose analyzer gives no typed summary (or an older one): the deprecated JSON.
    summary = _parse_json(m.summary_json)
    return summary if isinstance(summary, dict) else {"text": summary}


@dataclass(frozen=True)
class Decomposition:
    """The harmonic decomposition of one group of a pair, four-phase or sweep batch."""
    batch_id: int
    group_index: int
    state: str  # "pending", "succeeded" or "failed"
    run_ids: List[int]  # member runs, in phase order
    phases_deg: List[float]
    analyzer_version: str
    summary: Dict[str, Any] = field(repr=False)  # the server's summary (summary_dict)
    # "<channel>.odd", ".even", ".even_sub", ".even_super"; four-phase sets ".h0" to ".h3"
    parts: List[Channel] = field(repr=False)
    finished_at_unix_ms: int
    error: str = ""  # why the decomposition FAILED (it then has no parts)

    @property
    def part_names(self) -> List[str]:
        return [p.name for p in self.parts]

    @classmethod
    def from_proto(cls, m: runs_pb2.Decomposition) -> "Decomposition":
        summary = _decomposition_summary(m)
        return cls(
            batch_id=m.batch_id, group_index=m.group_index,
            state=_enum_word(runs_pb2.DecompositionState, m.state, "DECOMPOSITION_STATE_"),
            run_ids=list(m.run_ids), phases_deg=list(m.phases_deg),
            analyzer_version=m.analyzer_version,
            summary=summary,
            parts=[Channel.from_proto(p) for p in m.parts],
            finished_at_unix_ms=m.finished_at_unix_ms, error=m.error)


@dataclass(frozen=True)
class Spectrum:
    """The one-sided amplitude spectrum of one channel or part (engine/analysis
    amplitude_spectrum, docs/analysis.md): a sinusoid of amplitude a at a bin frequency
    shows as a, in the channel's unit; ``amplitude[0]`` is the mean."""
    channel: str
    frequency_hz: np.ndarray = field(repr=False)  # bin k at f0 + k df [Hz]
    amplitude: np.ndarray = field(repr=False)  # [unit of the channel]
    df_hz: float  # 1 / (n dt) [Hz]
    window: str  # "rectangular"
    record_samples: int  # n, the samples transformed

    @classmethod
    def from_proto(cls, m: runs_pb2.Spectrum) -> "Spectrum":
        amplitude = np.asarray(m.amplitude, dtype=np.float64)
        frequency = m.f0_hz + np.arange(len(amplitude), dtype=np.float64) * m.df_hz
        return cls(m.channel, frequency, amplitude, m.df_hz, m.window, m.record_samples)


@dataclass(frozen=True)
class Comparison:
    """Run B against run A (the reference) on one channel, over their common time span on
    A's grid, B interpolated linearly at A's times (the server's CompareRuns,
    docs/server.md)."""
    channel: str
    samples: int  # A's samples compared
    start_time_s: float  # first and last compared sample [s]
    end_time_s: float
    peak_a: float  # max |a|, max |b| [unit of the channel]
    peak_b: float
    peak_ratio: float  # max|b| / max|a| [-]
    rms_diff: float  # rms(b - a) at zero lag [unit of the channel]
    nrmse: float  # rms(b - a) / rms(a) at zero lag [-]
    correlation: float  # Pearson correlation at zero lag [-]
    lag_s: float  # lag of the best cross-correlation [s]; > 0 when b is late
    correlation_at_lag: float  # Pearson correlation of the overlap at lag_s [-]
    unit: str = ""  # "m", "deg", "N", "N m"; "" when the name has no known unit
    # Round-off in both runs beside the other compared channels of its unit (the sway of a
    # unidirectional case): its ratios (nrmse, correlations, lag) mean nothing.
    negligible: bool = False

    @classmethod
    def from_proto(cls, m: runs_pb2.ChannelComparison) -> "Comparison":
        return cls(channel=m.channel, samples=m.samples, start_time_s=m.start_time_s,
                   end_time_s=m.end_time_s, peak_a=m.peak_a, peak_b=m.peak_b,
                   peak_ratio=m.peak_ratio, rms_diff=m.rms_diff, nrmse=m.nrmse,
                   correlation=m.correlation, lag_s=m.lag_s,
                   correlation_at_lag=m.correlation_at_lag, unit=m.unit,
                   negligible=m.negligible)


@dataclass(frozen=True)
class CaseValidation:
    """A user case as the server would run it, checked without queueing anything."""
    canonical_spec: Dict[str, Any] = field(repr=False)  # every default explicit, basin inline
    case_name: str
    summary: "Case"  # the catalogue row of the case, with the derived columns

    @classmethod
    def from_proto(cls, m: catalog_pb2.ValidateCaseResponse) -> "CaseValidation":
        return cls(_parse_json(m.canonical_spec_json), m.case_name,
                   Case.from_proto(m.summary, m.canonical_spec_json))


@dataclass(frozen=True)
class Submission:
    """What a submission queued: its batch, the runs in (group, phase) order as stored at
    acknowledgement, and how many were answered from stored results."""
    batch: Batch
    runs: List[Run] = field(default_factory=list)
    reused_runs: int = 0

    @classmethod
    def from_proto(cls, m: runs_pb2.SubmitResponse) -> "Submission":
        return cls(Batch.from_proto(m.batch), [Run.from_proto(r) for r in m.runs], m.reused_runs)


@dataclass(frozen=True)
class Upload:
    """The run a measured upload made and the batch it joined or started."""
    run: Run
    batch: Batch

    @classmethod
    def from_proto(cls, m: runs_pb2.UploadResponse) -> "Upload":
        return cls(Run.from_proto(m.run), Batch.from_proto(m.batch))


@dataclass(frozen=True)
class CalibrationProgress:
    """Where a fit is (``basintwin.v1.CalibrationProgress``; docs/calibration.md, "The server
    job"). Figures not reached yet are 0 (no cost before the first iteration)."""
    stage: str  # "initial" (the starting point's runs), "iterating", "done"; "" while queued
    iteration: int  # Levenberg-Marquardt iterations done
    max_iterations: int
    cost: float  # 1/2 sum r^2 after the latest iteration [-]
    initial_cost: float  # at the start [-]
    gradient_max_norm: float
    step_norm: float  # in scaled parameters
    trust_region_radius: float
    step_accepted: bool
    engine_runs: int  # done
    engine_runs_per_iteration: int  # (2n + 1) x cases
    engine_runs_planned: int  # at most
    elapsed_s: float  # wall time of the fit so far [s]
    threads: int
    termination: str  # once done: "CONVERGENCE", "NO_CONVERGENCE" or "FAILURE"

    @property
    def fraction(self) -> float:
        """Engine runs done over the most planned, in [0, 1] (a fit that converges early
        ends below 1; a finished calibration's state says it ended)."""
        if self.engine_runs_planned <= 0:
            return 0.0
        return min(1.0, self.engine_runs / self.engine_runs_planned)

    @classmethod
    def from_proto(cls, m: calibration_pb2.CalibrationProgress) -> "CalibrationProgress":
        return cls(stage=m.stage, iteration=m.iteration, max_iterations=m.max_iterations,
                   cost=m.cost, initial_cost=m.initial_cost,
                   gradient_max_norm=m.gradient_max_norm, step_norm=m.step_norm,
                   trust_region_radius=m.trust_region_radius, step_accepted=m.step_accepted,
                   engine_runs=m.engine_runs,
                   engine_runs_per_iteration=m.engine_runs_per_iteration,
                   engine_runs_planned=m.engine_runs_planned, elapsed_s=m.elapsed_s,
                   threads=m.threads, termination=m.termination)


@dataclass(frozen=True)
class Calibration:
    """A calibration job: a floater's parameters fitted to records and features with Ceres
    over engine runs, in the server (``basintwin.v1.Calibration``; docs/calibration.md).

    ``spec``, ``result``, ``history``, ``floater`` and ``curves`` are filled only by
    ``Client.calibration(..., details=True)`` (lists and watches leave them out: inline
    records make them large); they are None otherwise, and the last four stay None until
    the fit ended with a result."""
    id: int
    name: str  # the spec's name
    label: str  # the submitter's label
    state: str  # one of RUN_STATES; "succeeded": the fit ended with a result
    error: str  # why it FAILED
    attempts: int  # times the fit was started (a restart after a crash starts it again)
    base_floater: str  # the base floater's id
    calibrated_floater: str  # the fitted floater's id, which cases may name once succeeded
    progress: CalibrationProgress
    created_at_unix_ms: int
    started_at_unix_ms: int
    finished_at_unix_ms: int
    spec: Optional[Dict[str, Any]] = field(default=None, repr=False)  # as the server checked it
    # The result (costs, iterations, termination, parameters with std_dev and bounds, ...).
    result: Optional[Dict[str, Any]] = field(default=None, repr=False)
    history: Optional[List[Dict[str, Any]]] = field(default=None, repr=False)  # per iteration
    floater: Optional[Dict[str, Any]] = field(default=None, repr=False)  # the fitted definition
    # Record and pair targets' measured, before and after series (decimated to 2000 samples).
    curves: Optional[Any] = field(default=None, repr=False)

    @property
    def done(self) -> bool:
        """True once the calibration is SUCCEEDED, FAILED or CANCELLED."""
        return self.state in FINAL_STATES

    @classmethod
    def from_proto(cls, m: calibration_pb2.Calibration) -> "Calibration":
        def optional_json(text: str) -> Any:
            return _parse_json(text) if text else None

        return cls(
            id=m.id, name=m.name, label=m.label,
            state=_enum_word(runs_pb2.RunState, m.state, "RUN_STATE_"), error=m.error,
            attempts=m.attempts, base_floater=m.base_floater,
            calibrated_floater=m.calibrated_floater,
            progress=CalibrationProgress.from_proto(m.progress),
            created_at_unix_ms=m.created_at_unix_ms, started_at_unix_ms=m.started_at_unix_ms,
            finished_at_unix_ms=m.finished_at_unix_ms, spec=optional_json(m.spec_json),
            result=optional_json(m.result_json), history=optional_json(m.history_json),
            floater=optional_json(m.floater_json), curves=optional_json(m.curves_json))
