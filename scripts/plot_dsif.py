#!/usr/bin/env python3
"""Draw K_I.png and K_II.png of a PeriDSIF cross-check from comparison.csv files.

Called by `peridsif cross-check`; also usable by hand:

    plot_dsif.py --output DIR --title TITLE [--window T0 T1] [--tip LABEL]...
                 [--static-label TEXT] [--transient-label TEXT]
                 [--freund T0 T1 C [--freund-running TS KV TIPS --exclusion E]]
                 --curves LABEL FILE [--curves LABEL FILE]...

One panel per crack tip; K normalised by sigma_0 sqrt(pi a) against time in
microseconds. With one --curves (empty label) the runs are told apart by colour;
with several (a sweep) each variant has its colour and the runs their line style.
When a tip runs (comparison.csv has speed_<run> columns, not all zero), a
second row of panels shows the tip speed of every run against the same time
axis, and Freund's running curve (K_stat before the start of motion TS, k(v)
K_stat after it, for the tips TIPS, 0-based, comma-separated) is drawn over
its window with the excluded interval [TS, TS + E] hatched.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RUN_STYLE = {  # colour, line style, width of one run in a single cross-check
    "fem": ("black", "-", 1.8),
    "pd_regular": ("tab:blue", "--", 1.5),
    "pd_irregular": ("tab:orange", "-.", 1.5),
}
SWEEP_STYLE = {"fem": "-", "pd_regular": "--", "pd_irregular": "-."}
MODE_LABEL = {"K_I": r"$K_I\,/\,\sigma_0\sqrt{\pi a}$", "K_II": r"$K_{II}\,/\,\sigma_0\sqrt{\pi a}$"}


def run_title(run):
    return "FEM" if run == "fem" else "PD, " + run.split("_", 1)[1] + " particles"


def read(file):
    """Columns of a comparison.csv by tip: {tip: {column: [values]}}."""
    with open(file, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_dsif.py: {file} holds no rows")
    tips = {}
    for row in rows:
        tip = tips.setdefault(int(row["tip"]), {k: [] for k in row if k != "tip"})
        for k, v in row.items():
            if k != "tip":
                tip[k].append(float(v))
    return tips


def runs_of(columns):
    return [c[len("K_I_"):] for c in columns if c.startswith("K_I_") and
            c not in ("K_I_static", "K_I_freund")]


def line_style(run, variant, sweep, colours):
    """Colour, line style and width of a run: by run alone, or in a sweep by variant and run."""
    if sweep:
        return colours[variant % len(colours)], SWEEP_STYLE.get(run, ":"), 1.4
    return RUN_STYLE.get(run, ("tab:green", ":", 1.4))


def running(data):
    """Whether any run of any file has a tip with a nonzero speed."""
    return any(any(v > 0.0 for v in col[c]) for _, tips in data for col in tips.values()
               for c in col if c.startswith("speed_"))


def freund_points(t0, t1, c, start=None, k=1.0):
    """Freund's K_I/K_0 on [t0, t1] (us): c sqrt(t - t0), times k from start on."""
    if start is None or not t0 < start < t1:
        factor = k if start is not None and start <= t0 else 1.0
        return [(1e6 * (t0 + (t1 - t0) * j / 200), factor * c * math.sqrt((t1 - t0) * j / 200))
                for j in range(201)]
    before = [(1e6 * (t0 + (start - t0) * j / 100), c * math.sqrt((start - t0) * j / 100))
              for j in range(101)]
    after = [(1e6 * (start + (t1 - start) * j / 100),
              k * c * math.sqrt(start - t0 + (t1 - start) * j / 100)) for j in range(101)]
    return before + after


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--output", required=True)
    p.add_argument("--title", default="")
    p.add_argument("--window", nargs=2, type=float)
    p.add_argument("--tip", action="append", default=[])
    p.add_argument("--static-label", default="")
    p.add_argument("--transient-label", default="")
    p.add_argument("--freund", nargs=3, type=float, metavar=("T0", "T1", "C"),
                   help="draw K_I/K_0 = C sqrt(t - T0) on [T0, T1] (s) as a smooth curve")
    p.add_argument("--freund-running", nargs=3, metavar=("TS", "KV", "TIPS"),
                   help="the tips TIPS (0-based, comma-separated) start to run at TS (s): "
                   "Freund's curve drops by the factor KV there")
    p.add_argument("--exclusion", type=float, default=0.0,
                   help="the time after TS left out of the Freund scores (s), hatched")
    p.add_argument("--curves", nargs=2, action="append", required=True, metavar=("LABEL", "FILE"))
    a = p.parse_args()

    data = [(label, read(file)) for label, file in a.curves]
    n_tips = max(len(tips) for _, tips in data)
    sweep = len(data) > 1
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    moving = running(data)
    start = factor = None
    running_tips = set()
    if a.freund_running:
        start, factor = float(a.freund_running[0]), float(a.freund_running[1])
        running_tips = {int(x) for x in a.freund_running[2].split(",") if x.strip()}

    for mode in ("K_I", "K_II"):
        if moving:
            fig, axes = plt.subplots(2, n_tips, figsize=(5.6 * n_tips + 0.6, 6.2), sharey="row",
                                     sharex="col", squeeze=False,
                                     gridspec_kw={"height_ratios": [3.0, 1.1]})
        else:
            fig, axes = plt.subplots(1, n_tips, figsize=(5.6 * n_tips + 0.6, 4.4), sharey=True,
                                     squeeze=False)
        for tip in range(n_tips):
            ax = axes[0][tip]
            if a.window:
                ax.axvspan(a.window[0] * 1e6, a.window[1] * 1e6, color="0.93", zorder=0,
                           label="metrics window")
            for v, (label, tips) in enumerate(data):
                if tip not in tips:
                    continue
                col = tips[tip]
                t = [x * 1e6 for x in col["time"]]
                for run in runs_of(col):
                    colour, style, width = line_style(run, v, sweep, colours)
                    name = f"{label}, {run_title(run)}" if sweep else run_title(run)
                    ax.plot(t, col[f"{mode}_{run}"], color=colour, linestyle=style,
                            linewidth=width, label=name)
                static = col.get(f"{mode}_static", [])
                if static and not math.isnan(static[0]):
                    ax.axhline(static[0], color="0.45" if not sweep else colours[v % len(colours)],
                               linestyle=":", linewidth=1.3,
                               label=a.static_label or f"{label}, static")
                freund = col.get("K_I_freund", []) if mode == "K_I" else []
                pts = [(x, y) for x, y in zip(t, freund) if not math.isnan(y)]
                if a.freund and mode == "K_I" and not sweep:
                    t0, t1, c = a.freund
                    if tip in running_tips:
                        pts = freund_points(t0, t1, c, start, factor)
                        if a.exclusion > 0.0 and v == 0:
                            ax.axvspan(start * 1e6, (start + a.exclusion) * 1e6, facecolor="none",
                                       edgecolor="tab:green", hatch="///", linewidth=0.0,
                                       alpha=0.5, zorder=0, label="left out of the Freund score")
                    else:
                        pts = freund_points(t0, t1, c)
                if pts:
                    ax.plot([x for x, _ in pts], [y for _, y in pts],
                            color="tab:green" if not sweep else colours[v % len(colours)],
                            linestyle=(0, (1, 1)), linewidth=3.0, alpha=0.8,
                            label=a.transient_label or f"{label}, Freund")
            ax.axhline(0.0, color="0.7", linewidth=0.6, zorder=1)
            if tip == 0:
                ax.set_ylabel(MODE_LABEL[mode])
            if moving:
                # The tip speed of every run, below the K panel.
                sp = axes[1][tip]
                for v, (_, tips) in enumerate(data):
                    col = tips.get(tip, {})
                    for run in [r for r in runs_of(col) if f"speed_{r}" in col]:
                        colour, style, width = line_style(run, v, sweep, colours)
                        sp.plot([x * 1e6 for x in col["time"]], col[f"speed_{run}"],
                                color=colour, linestyle=style, linewidth=width)
                sp.set_ylim(bottom=0.0)
                sp.grid(True, linewidth=0.4, alpha=0.5)
                sp.set_xlabel(r"time $t$ ($\mu$s)")
                if tip == 0:
                    sp.set_ylabel("tip speed (m/s)")
                sp.set_xlim(left=0.0)
            else:
                ax.set_xlabel(r"time $t$ ($\mu$s)")
            if tip < len(a.tip):
                ax.set_title(a.tip[tip], fontsize=10)
            ax.grid(True, linewidth=0.4, alpha=0.5)
            ax.set_xlim(left=0.0)
        handles, labels = axes[0][0].get_legend_handles_labels()
        if moving:  # long labels on their own lines, two columns per tip at most
            labels = [x.replace("; ", ";\n") for x in labels]
        columns = min(4 if not moving else 2 * n_tips, len(labels))
        fig.legend(handles, labels, loc="lower center", ncol=columns, fontsize=8,
                   frameon=False, bbox_to_anchor=(0.5, 0.0))
        tex = {"K_I": "$K_I$", "K_II": "$K_{II}$"}[mode]
        fig.suptitle(f"{a.title}: {tex}" if a.title else tex)
        rows = math.ceil(len(labels) / columns)
        if moving:
            rows += sum(x.count("\n") for x in labels[1::columns]) // 2 + 1
        fig.tight_layout(rect=(0, 0.03 + (0.032 if moving else 0.045) * rows, 1, 1))
        out = os.path.join(a.output, f"{mode}.png")
        fig.savefig(out, dpi=150)
        plt.close(fig)
        print(out)


if __name__ == "__main__":
    main()
