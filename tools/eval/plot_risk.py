#!/usr/bin/env python3
"""Draws the Fig. 3-style plots of `lsre eval`: for each clip in plots.json,
V_t and the state's signal (g_t averaged) over time with the zero line, both
hysteresis bands (the risk state's and the early warning's), the annotated
event (onset to end), where the warning that reaches the event starts and
where the event is first flagged, and below, the frames where the risk state
is unsafe, where the early warning is on, and the truth.

Usage: plot_risk.py PLOTS_JSON OUTPUT_FOLDER
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_trace(path):
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    if not rows:
        raise SystemExit(f"plot_risk: {path}: no frames")
    column = lambda name, kind=float: [kind(row[name]) for row in rows]  # noqa: E731
    return {name: column(name) for name in ("t_s", "margin", "value", "state_signal")} | {
        "flagged": column("flagged", int),
        "warning": column("warning", int),
        "gt_unsafe": column("gt_unsafe", int),
    }


def shade_runs(axis, times, mask, step, **style):
    """Shades each run of consecutive frames where mask is set."""
    start = None
    for t, on in zip(times + [times[-1] + step], mask + [0]):
        if on and start is None:
            start = t
        elif not on and start is not None:
            axis.axvspan(start, t, **style)
            start = None


def plot(entry, output_folder):
    trace = read_trace(entry["csv"])
    times = trace["t_s"]
    step = times[1] - times[0] if len(times) > 1 else 0.1
    figure, (axis, strip) = plt.subplots(
        2, 1, figsize=(9, 4.6), sharex=True, gridspec_kw={"height_ratios": [5, 1.5]}
    )
    window = entry["state_window"]
    axis.plot(times, trace["value"], color="tab:blue", label="V_t (rollout value): the warning's signal")
    axis.plot(times, trace["state_signal"], color="tab:gray", linestyle="--", linewidth=1,
              label=f"g_t over {window} ticks: the state's signal" if window > 1 else "g_t: the state's signal")
    axis.axhline(0.0, color="black", linewidth=0.8)
    axis.axhspan(*entry["state_band"], color="tab:gray", alpha=0.25, label="state band")
    axis.axhspan(*entry["warning_band"], color="tab:orange", alpha=0.25, label="warning band")
    for number, event in enumerate(entry["events"]):
        axis.axvspan(event["onset_s"], event["end_s"], color="tab:red", alpha=0.08,
                     label="annotated event" if number == 0 else None)
        axis.axvline(event["onset_s"], color="tab:red", linewidth=1.2, label="onset" if number == 0 else None)
        if event["detection_s"] is not None:
            lead = event["onset_s"] - event["warning_start_s"]
            axis.axvline(event["warning_start_s"], color="tab:green", linewidth=1.2, linestyle="-.",
                         label=f"warning from ({lead:+.1f} s lead)")
            axis.axvline(event["detection_s"], color="tab:green", linewidth=1.2, linestyle=":",
                         label="detected (first flag in the event)")
    axis.set_ylabel("margin / value")
    axis.set_title(entry["title"])
    axis.legend(loc="lower left", fontsize=7, ncol=2)
    third = 1.0 / 3.0
    shade_runs(strip, times, trace["gt_unsafe"], step, color="tab:red", alpha=0.35, ymin=2 * third, ymax=1.0)
    shade_runs(strip, times, trace["flagged"], step, color="tab:gray", alpha=0.6, ymin=third, ymax=2 * third)
    shade_runs(strip, times, trace["warning"], step, color="tab:orange", alpha=0.6, ymin=0.0, ymax=third)
    strip.set_yticks([third / 2, 1.5 * third, 2.5 * third], ["warning", "unsafe", "truth"])
    strip.set_xlabel("time (s)")
    figure.tight_layout()
    name = os.path.basename(entry["clip"].rstrip("/")) + ".png"
    path = os.path.join(output_folder, name)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    with open(sys.argv[1]) as file:
        entries = json.load(file)
    os.makedirs(sys.argv[2], exist_ok=True)
    for entry in entries:
        print(plot(entry, sys.argv[2]))


if __name__ == "__main__":
    main()
