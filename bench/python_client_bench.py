#!/usr/bin/python3
"""Whole-process benchmark of the Python client (docs/python.md), against a real
basintwin-server on loopback: upload, series download and decomposition download of a
30-channel, 60 s, 200 Hz record (12,001 samples per channel), and the CSV round trip.
Uploads are used so that the engine's run time is not part of the figures.

    BASINTWIN_BIN_DIR=build/bin PYTHONPATH=build/python:clients/python \\
        /usr/bin/python3 bench/python_client_bench.py [--repeat 5]

Prints the median wall time and CPU time of this process per operation; record them in
bench/RESULTS.md with the date and the machine's load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "clients" / "python" / "tests"))

import basintwin  # noqa: E402
from server_process import ServerProcess  # noqa: E402

CHANNELS = 30
SAMPLES = 12_001  # 60 s at 200 Hz, both ends included
DT = 0.005


def record(sign: float):
    t = np.arange(SAMPLES) * DT
    rng = np.random.default_rng(7)
    data = {"time": t}
    for c in range(CHANNELS):
        phase = rng.uniform(0, 2 * np.pi)
        eta = 0.1 * np.cos(2 * np.pi * 0.5 * (t - 30) + phase) * np.exp(-((t - 30) / 6) ** 2)
        data[f"eta.P{c}"] = sign * eta + 0.2 * eta ** 2
    return data


def measure(label, repeat, action):
    walls, cpus = [], []
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        action()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    print(f"| {label} | {1000 * statistics.median(walls):.0f} ms | "
          f"{1000 * statistics.median(cpus):.0f} ms |", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    crest, trough = record(1.0), record(-1.0)
    server = ServerProcess()
    try:
        client = basintwin.Client(server.address, timeout=120)
        uploads = []
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; "
              f"{CHANNELS} channels x {SAMPLES} samples; median of {args.repeat}")
        print("| operation | wall | client CPU |\n|---|---|---|")
        measure("upload (arrays, client streaming)", args.repeat,
                lambda: uploads.append(client.upload(crest, 0.0, "bench")))
        run = uploads[0].run
        measure("series (all channels to a numpy dict)", args.repeat, lambda: client.series(run))
        second = client.upload(trough, 180.0, "bench", pair_with=run)
        client.wait(second, timeout=300)
        parts = client.decomposition(second).part_names
        measure(f"decomposition_series ({len(parts)} parts)", args.repeat,
                lambda: client.decomposition_series(second))
        path = Path(tempfile.mkdtemp(prefix="basintwin-bench-")) / "record.csv"
        measure("write_csv", args.repeat, lambda: basintwin.write_csv(path, crest))
        measure(f"read_csv ({path.stat().st_size / 1e6:.1f} MB)", args.repeat,
                lambda: basintwin.read_csv(path))
        client.close()
    finally:
        server.cleanup()


if __name__ == "__main__":
    main()
