#!/usr/bin/python3
"""The paper's surge figure for F14, from a BasinTwin server (docs/python.md).

Aliyar et al. (2024), figure "F14: Surge and Pitch responses", surge half: row 1 the free
surface elevation of the incident (crest-focused) and phase-shifted (trough-focused) waves
at a wave gauge, row 2 the total surge of both runs, rows 3 to 5 the odd, even
subharmonic and even superharmonic surge, on one time axis. The paper scales surge by a
proprietary length xi*_1; this figure keeps metres and writes each part's peak relative to
the odd peak (the numbers the paper quotes: about 75 % for the F14 surge subharmonic).

    PYTHONPATH=build/python:clients/python /usr/bin/python3 \\
        clients/python/examples/paper_surge_figure.py --server 127.0.0.1:50051 --out f14_surge.png

The script submits the case as a crest/trough pair (the server answers from stored results
when the same pair already ran) or takes an existing pair batch with --batch, waits for it
with a progress line on stderr, fetches the twins' series and the decomposition, and saves
the PNG. Exit status 0 on success, 1 with a one-line error otherwise.
"""

from __future__ import annotations

import argparse
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402

import basintwin  # noqa: E402


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", default=None,
                        help="HOST:PORT of the server (default: BASINTWIN_SERVER or "
                             "127.0.0.1:50051)")
    parser.add_argument("--case", default="F14", help="catalogue case to pair (default F14)")
    parser.add_argument("--batch", type=int, default=None,
                        help="use this existing pair batch instead of submitting")
    parser.add_argument("--group", type=int, default=0,
                        help="group of a multi-case batch given with --batch, from 0 (the paper "
                             "matrix: 0 F11, 1 m1F11, ...; default 0)")
    parser.add_argument("--gauge", default="WG9",
                        help="wave gauge of row 1 (default WG9, the paper's main probe)")
    parser.add_argument("--response", default="surge",
                        help="response channel of rows 2-5 (default surge; pitch works too)")
    parser.add_argument("--from", dest="start_s", type=float, default=20.0,
                        help="start of the plotted window [s] (default 20)")
    parser.add_argument("--to", dest="end_s", type=float, default=60.0,
                        help="end of the plotted window [s] (default 60)")
    parser.add_argument("--timeout", type=float, default=1800.0,
                        help="longest wait for the pair [s] (default 1800)")
    parser.add_argument("--dpi", type=int, default=150)
    parser.add_argument("--out", required=True, help="PNG file to write")
    return parser.parse_args(argv)


def progress_printer(label):
    last = {"line": None}

    def show(batch):
        line = f"{label}: {batch.state} {100 * batch.progress:.0f}%"
        # One line per change of state and per tenth of progress, as the CLI off a terminal.
        key = (batch.state, int(10 * batch.progress))
        if key != last["line"]:
            print(line, file=sys.stderr, flush=True)
            last["line"] = key

    return show


def ratio_text(summary, channel, part):
    for entry in summary.get("channels", []):
        if entry.get("channel") == channel:
            peak = (entry.get("parts") or {}).get(part)
            if peak and peak.get("ratio_to_odd") is not None:
                return f"peak {100 * peak['ratio_to_odd']:.1f} % of odd"
    return ""


def unit_label(channel):
    unit = basintwin.unit_of(channel)
    return f" [{unit}]" if unit else ""


def draw(out, case, batch_id, gauge, response, crest, trough, parts, summary, window, dpi):
    eta = f"eta.{gauge}"
    rows = [
        ("elevation", [(crest, eta, "crest-focused (psi = 0)"),
                       (trough, eta, "trough-focused (psi = 180)")], f"eta {gauge}"),
        ("total", [(crest, response, "crest-focused"), (trough, response, "trough-focused")],
         response),
        ("odd", [(parts, f"{response}.odd", "odd")], "odd"),
        ("even_sub", [(parts, f"{response}.even_sub", "even sub")], "even sub"),
        ("even_super", [(parts, f"{response}.even_super", "even super")], "even super"),
    ]
    figure, axes = plt.subplots(len(rows), 1, sharex=True, figsize=(8.0, 10.0))
    colours = ["tab:blue", "tab:red"]
    for axis, (part, curves, ylabel) in zip(axes, rows):
        for (data, channel, label), colour in zip(curves, colours):
            axis.plot(data["time"], data[channel], color=colour if len(curves) > 1 else "k",
                      linewidth=0.8, label=label)
        unit = unit_label(eta if part == "elevation" else response)
        axis.set_ylabel(ylabel + unit)
        axis.grid(True, linewidth=0.3, alpha=0.6)
        axis.axhline(0.0, color="0.5", linewidth=0.4)
        if len(curves) > 1:
            axis.legend(loc="upper right", fontsize=7, frameon=False)
        if part in ("even_sub", "even_super"):
            text = ratio_text(summary, response, part)
            if text:
                axis.text(0.01, 0.85, text, transform=axis.transAxes, fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[-1].set_xlim(*window)
    figure.suptitle(f"{case}: {response} response, harmonic decomposition of the crest/trough "
                    f"pair\n(BasinTwin batch {batch_id}; elevation at {gauge})", fontsize=10)
    figure.tight_layout(rect=(0, 0, 1, 0.96))
    figure.savefig(out, dpi=dpi)
    plt.close(figure)


def main(argv=None):
    args = parse_args(argv)
    try:
        with basintwin.Client(args.server) as client:
            if args.batch is None:
                submission = client.submit_pair(args.case, label=f"{args.case} surge figure")
                batch = submission.batch
                reused = f", {submission.reused_runs} from stored results" \
                    if submission.reused_runs else ""
                print(f"submitted {args.case} as pair batch {batch.id}{reused}", file=sys.stderr)
            else:
                batch = client.batch(args.batch)
            batch = client.wait(batch, progress=progress_printer(f"batch {batch.id}"),
                                timeout=args.timeout)
            if batch.state != "succeeded":
                raise SystemExit(f"paper_surge_figure: batch {batch.id} ended {batch.state}")
            if not 0 <= args.group < batch.group_count:
                raise SystemExit(f"paper_surge_figure: --group = {args.group}: batch {batch.id} "
                                 f"has groups 0 to {batch.group_count - 1}")
            decomposition = client.decomposition(batch, args.group)
            phases = dict(zip(decomposition.phases_deg, decomposition.run_ids))
            if 0.0 not in phases or 180.0 not in phases:
                raise SystemExit(f"paper_surge_figure: batch {batch.id} is not a crest/trough "
                                 f"pair (phases {decomposition.phases_deg})")
            channels = [f"eta.{args.gauge}", args.response]
            crest = client.series(phases[0.0], channels)
            trough = client.series(phases[180.0], channels)
            parts = client.decomposition_series(batch, args.group, channels=[args.response])
            case = client.run(phases[0.0]).case_name
            if batch.group_count > 1:
                print(f"batch {batch.id} group {args.group} of {batch.group_count}: {case}",
                      file=sys.stderr)
            draw(args.out, case, batch.id, args.gauge, args.response, crest, trough, parts,
                 decomposition.summary, (args.start_s, args.end_s), args.dpi)
    except basintwin.BasinTwinError as error:
        print(f"paper_surge_figure: error: {error.message}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
