#!/usr/bin/env python3
"""Plots the calibration showcase (docs/calibration.md, "Showcase") from its output folder.

Usage: python3 docs/examples/plot_calibration_showcase.py SHOWCASE_OUT [IMAGES_DIR]

SHOWCASE_OUT is the folder `calibration_showcase_test` writes (BASINTWIN_SHOWCASE_OUT): its
history.csv (one row per Levenberg-Marquardt iteration) and predictions.json (per case, each
figure for the built-in and the calibrated floater). Writes calibration-cost.png and
calibration-predictions.png into IMAGES_DIR (default docs/images). The paper's values are the
ones the showcase section quotes (Aliyar et al. 2024, section 7): F11 is the fit's target, F14
the hold-out that was never a target.
"""

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# figure name in predictions.json -> (label, paper F11, paper F14); None where the paper
# gives no number.
FIGURES = [
    ("surge sub/odd", "surge even_sub / odd", 0.40, 0.75),
    ("pitch sub/odd", "pitch even_sub / odd", 0.40, 0.45),
    ("front sub/odd tension", "front line even_sub / odd", None, 0.80),
    ("surge super/odd", "surge even_super / odd", 0.05, None),
]


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    images = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(__file__).resolve().parent.parent / "images"
    images.mkdir(parents=True, exist_ok=True)

    with open(out / "history.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    iterations = [int(r["iteration"]) for r in rows]
    cost = [float(r["cost"]) for r in rows]
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.semilogy(iterations, cost, "o-")
    ax.set_xlabel("Levenberg-Marquardt iteration")
    ax.set_ylabel("cost [-]")
    ax.set_title("TetraSub showcase fit: cost per iteration (rejected steps rise)")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(images / "calibration-cost.png", dpi=120)

    predictions = json.loads((out / "predictions.json").read_text())
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, case, paper_index in ((axes[0], "F11", 2), (axes[1], "F14", 3)):
        figures = predictions[case]
        labels, builtin, calibrated, paper = [], [], [], []
        for key, label, p11, p14 in FIGURES:
            entry = figures.get(key)
            if entry is None:
                continue
            labels.append(label)
            builtin.append(entry["built_in"])
            calibrated.append(entry["calibrated"])
            paper.append(p11 if paper_index == 2 else p14)
        x = range(len(labels))
        ax.bar([i - 0.25 for i in x], builtin, width=0.25, label="built-in")
        ax.bar(list(x), calibrated, width=0.25, label="calibrated")
        ax.bar([i + 0.25 for i in x], [p if p is not None else 0 for p in paper], width=0.25,
               label="paper (none: no number given)", hatch="//", fill=False)
        ax.set_xticks(list(x))
        ax.set_xticklabels(labels, rotation=20, ha="right", fontsize=8)
        ax.set_title(f"{case} ({'fit target' if case == 'F11' else 'hold-out, never a target'})")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].set_ylabel("peak ratio [-]")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(images / "calibration-predictions.png", dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
