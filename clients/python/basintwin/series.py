"""Time series on the client: chunks assembled into numpy arrays, dicts of channels with
their ``time``, pandas DataFrames, and the CSV format every BasinTwin tool reads and writes
(docs/conventions.md: a header row, ``time`` [s] first, one column per channel)."""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from typing import Dict, Iterable, List, Mapping, Sequence, Union

import grpc
import numpy as np

from basintwin.errors import BasinTwinError

__all__ = [
    "Series", "assemble_chunks", "series_dict", "to_dataframe", "read_csv", "write_csv",
    "unit_of", "uniform_grid",
]

# Two channels share a time grid when their start times and steps agree to this fraction
# of the step: far below one sample, far above the rounding of a stored double. (The CLI's
# rule, client-cli/csv.cpp.)
GRID_TOLERANCE = 1e-9
# A record is uniformly sampled when every step is within this fraction of the mean step:
# looser than the rounding of times written with 6 to 9 significant digits (as the CLI).
UNIFORM_STEP_TOLERANCE = 1e-6


@dataclass
class Series:
    """One channel's samples: sample i is at ``start_time_s + i * dt_s`` [s]."""
    name: str
    start_time_s: float
    dt_s: float
    values: np.ndarray  # float64, in the channel's unit ([m], [deg], [N], [N m])

    @property
    def time(self) -> np.ndarray:
        """The sample times [s], computed as the CLI's CSV export does (start + i * dt)."""
        return self.start_time_s + np.arange(len(self.values), dtype=np.float64) * self.dt_s


def assemble_chunks(chunks: Iterable) -> List[Series]:
    """Joins the ``SeriesChunk`` messages of StreamSeries / StreamDecomposition into one
    Series per channel, in the order the server sent them. Chunks of a channel must arrive
    in order and without gaps (BasinTwinError(DATA_LOSS) otherwise)."""
    series: List[Series] = []
    filled = 0
    for chunk in chunks:
        if not series or series[-1].name != chunk.channel:
            if series and filled != len(series[-1].values):
                raise BasinTwinError(
                    grpc.StatusCode.DATA_LOSS,
                    f"the server ended channel {series[-1].name} after {filled} of "
                    f"{len(series[-1].values)} samples.")
            if chunk.first_index != 0:
                raise BasinTwinError(
                    grpc.StatusCode.DATA_LOSS,
                    f"the server sent channel {chunk.channel} starting at sample "
                    f"{chunk.first_index}, not 0.")
            total = max(int(chunk.total_samples), len(chunk.values))
            series.append(Series(chunk.channel, chunk.start_time_s, chunk.dt_s,
                                 np.empty(total, dtype=np.float64)))
            filled = 0
        current = series[-1]
        if chunk.first_index != filled:
            raise BasinTwinError(
                grpc.StatusCode.DATA_LOSS,
                f"the server sent channel {chunk.channel} out of order (sample "
                f"{chunk.first_index} after {filled}).")
        values = np.asarray(chunk.values, dtype=np.float64)
        end = filled + len(values)
        if end > len(current.values):
            current.values = np.concatenate([current.values[:filled], values])
        else:
            current.values[filled:end] = values
        filled = end
    if series and filled != len(series[-1].values):
        raise BasinTwinError(
            grpc.StatusCode.DATA_LOSS,
            f"the server ended channel {series[-1].name} after {filled} of "
            f"{len(series[-1].values)} samples.")
    return series


def series_dict(series: Sequence[Series]) -> Dict[str, np.ndarray]:
    """``{"time": t, name: values, ...}`` for channels on one time grid (the grid of a CSV
    export); BasinTwinError(INVALID_ARGUMENT, field "channels") naming two channels that do
    not share it."""
    result: Dict[str, np.ndarray] = {}
    if not series:
        result["time"] = np.empty(0)
        return result
    first = series[0]
    step = first.dt_s if first.dt_s > 0 else 1.0
    for s in series:
        if (abs(s.dt_s - first.dt_s) > GRID_TOLERANCE * step
                or abs(s.start_time_s - first.start_time_s) > GRID_TOLERANCE * step
                or len(s.values) != len(first.values)):
            raise BasinTwinError(
                grpc.StatusCode.INVALID_ARGUMENT,
                f"channels = {first.name} (start {first.start_time_s!r} s, dt {first.dt_s!r} s, "
                f"{len(first.values)} samples) and {s.name} (start {s.start_time_s!r} s, dt "
                f"{s.dt_s!r} s, {len(s.values)} samples): do not share a time grid; fetch them "
                "separately (channels=[...]) or use stream_series()", "channels")
    result["time"] = first.time
    for s in series:
        result[s.name] = s.values
    return result


def to_dataframe(data: Mapping[str, np.ndarray]):
    """A pandas DataFrame of a series dict: one column per channel, indexed by ``time`` [s].
    pandas is optional; ImportError with a sentence when it is not installed."""
    try:
        import pandas as pd
    except ImportError as error:
        raise ImportError("basintwin: DataFrames need pandas (Debian: apt-get install "
                          "python3-pandas); without it, use the dict of numpy arrays") from error
    columns = {name: values for name, values in data.items() if name != "time"}
    index = pd.Index(np.asarray(data["time"], dtype=np.float64), name="time")
    return pd.DataFrame(columns, index=index)


def uniform_grid(time: np.ndarray, what: str = "time"):
    """(start_time_s, dt_s) of a uniformly sampled time column; BasinTwinError naming
    ``what`` when it has fewer than two samples, does not increase or is not uniform
    (every step within 1e-6 of the mean step, as the CLI's upload)."""
    t = np.asarray(time, dtype=np.float64)
    if t.ndim != 1 or len(t) < 2:
        raise BasinTwinError.invalid(what, f"{len(t) if t.ndim == 1 else t.shape} sample(s)",
                                     "needs at least two samples")
    if not np.all(np.isfinite(t)):
        index = int(np.argmin(np.isfinite(t)))
        raise BasinTwinError.invalid(f"{what}[{index}]", t[index], "must be a finite time [s]")
    dt = (t[-1] - t[0]) / (len(t) - 1)
    if not dt > 0:
        raise BasinTwinError.invalid(what, f"[{t[0]!r} ... {t[-1]!r}]", "time must increase")
    steps = np.diff(t)
    bad = np.nonzero(np.abs(steps - dt) > UNIFORM_STEP_TOLERANCE * dt)[0]
    if len(bad):
        i = int(bad[0])
        raise BasinTwinError.invalid(
            what, f"... {t[i]!r}, {t[i + 1]!r} ...",
            f"not uniformly sampled (step {steps[i]!r} s after sample {i} where the mean step "
            f"is {dt!r} s); resample the record first")
    return float(t[0]), float(dt)


def unit_of(name: str) -> str:
    """The unit of a channel named as in docs/conventions.md ("" when the name is not one):
    m for eta.*, paddle.stroke, surge, sway, heave; deg for roll, pitch, yaw; N for
    tensions and forces; N m for moments. Decomposed parts keep their channel's unit."""
    for suffix in (".odd", ".even_sub", ".even_super", ".even", ".h0", ".h1", ".h2", ".h3"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    if name.startswith("eta.") or name in ("paddle.stroke", "surge", "sway", "heave"):
        return "m"
    if name in ("roll", "pitch", "yaw"):
        return "deg"
    if name.startswith("tension.") or name.startswith("force.F"):
        return "N"
    if name.startswith("force.M"):
        return "N m"
    return ""


PathLike = Union[str, "os.PathLike[str]"]


def read_csv(path: PathLike) -> Dict[str, np.ndarray]:
    """Reads a BasinTwin CSV (header row, ``time`` [s] first, one column per channel, every
    cell a finite number) into ``{"time": t, channel: values, ...}``. Errors name the file,
    the line and the column (BasinTwinError, INVALID_ARGUMENT, field = the column)."""
    name = os.fspath(path)
    try:
        handle = open(name, newline="")
    except OSError as error:
        raise BasinTwinError(grpc.StatusCode.INVALID_ARGUMENT,
                             f"{name}: cannot read the file ({error.strerror})", "path") from None
    with handle:
        rows = csv.reader(handle)
        header: List[str] = []
        line = 0
        for cells in rows:
            line += 1
            if any(c.strip() for c in cells):
                header = [c.strip() for c in cells]
                break

        def bad(what: str, field: str) -> BasinTwinError:
            return BasinTwinError(grpc.StatusCode.INVALID_ARGUMENT, f"{name} line {line}: {what}",
                                  field)

        if not header:
            raise bad("the file is empty; it needs a header row time,<channel>,...", "time")
        if header[0] != "time":
            raise bad(f"the first column is \"{header[0]}\"; it must be time [s]", header[0])
        if len(header) < 2:
            raise bad("the header names no channel after time", "time")
        for c, column in enumerate(header):
            if not column:
                raise bad(f"column {c + 1} has no name", f"column {c + 1}")
        if len(set(header)) != len(header):
            twice = next(h for h in header if header.count(h) > 1)
            raise bad(f"column {twice} appears twice", twice)
        columns: List[List[float]] = [[] for _ in header]
        for cells in rows:
            line += 1
            if not any(c.strip() for c in cells):
                continue
            if len(cells) != len(header):
                raise bad(f"{len(cells)} cells where the header has {len(header)}", "columns")
            for c, cell in enumerate(cells):
                text = cell.strip()
                try:
                    value = float(text)
                except ValueError:
                    value = math.nan
                if not text or not math.isfinite(value):
                    raise bad(f"column {header[c]} = \"{text}\": must be a finite number",
                              header[c])
                columns[c].append(value)
    data = {h: np.asarray(v, dtype=np.float64) for h, v in zip(header, columns)}
    if len(data["time"]) < 2:
        raise BasinTwinError(grpc.StatusCode.INVALID_ARGUMENT,
                             f"{name}: the file needs at least two rows of samples", "time")
    try:
        uniform_grid(data["time"], "time")
    except BasinTwinError as error:
        raise BasinTwinError(error.code, f"{name}: {error.message}", "time") from None
    return data


def write_csv(path: PathLike, data: Mapping[str, np.ndarray]) -> None:
    """Writes ``{"time": t, channel: values, ...}`` as a BasinTwin CSV, every value in the
    shortest text that reads back to the same double (as the CLI's export)."""
    if "time" not in data:
        raise BasinTwinError.invalid("data", sorted(data), "needs a \"time\" entry [s]")
    names = [n for n in data if n != "time"]
    columns = [np.asarray(data["time"], dtype=np.float64)]
    columns += [np.asarray(data[n], dtype=np.float64) for n in names]
    for n, column in zip(["time"] + names, columns):
        if column.shape != columns[0].shape:
            raise BasinTwinError.invalid(f"data['{n}']", f"{column.shape[0]} samples",
                                         f"must have as many as time ({columns[0].shape[0]})")
    with open(os.fspath(path), "w", newline="") as out:
        out.write(",".join(["time"] + names) + "\n")
        for row in zip(*(c.tolist() for c in columns)):
            out.write(",".join(repr(v) for v in row) + "\n")
