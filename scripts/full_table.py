#!/usr/bin/env python3
"""The README's cross-check tables from the output of cross_check/run_full.sh.

    full_table.py OUTDIR > table.md

Reads OUTDIR/<case>[/<variant>]/metrics.csv and runs.csv, the convergence runs
and the FEM refinement comparisons; prints Markdown. Standard library only.
"""
import csv
import glob
import os
import sys


def read_metrics(directory):
    """(rows, checks) of a metrics.csv."""
    with open(os.path.join(directory, "metrics.csv"), newline="") as f:
        text = f.read().split("\n\n")
    rows = list(csv.DictReader(text[0].splitlines()))
    checks = [r for r in csv.reader(text[1].splitlines()[1:])] if len(text) > 1 else []
    return rows, checks


def read_runs(directory):
    with open(os.path.join(directory, "runs.csv"), newline="") as f:
        return list(csv.DictReader(f))


def pct(x):
    return f"{100 * float(x):.2f} %"


def worst(checks, prefix, run):
    values = [float(c[2]) for c in checks if c[1].startswith(prefix) and run in c[1]]
    return pct(max(values)) if values else "-"


def case_rows(label, directory):
    rows, checks = read_metrics(directory)
    runs = {r["run"]: r for r in read_runs(directory)}
    out = []
    for run in dict.fromkeys(r["method"] for r in rows):
        title = run.split("_", 1)[1]
        cell = {}
        for mode in ("K_I", "K_II"):
            mine = [r for r in rows if r["method"] == run and r["mode"] == mode]
            cell[mode] = (max(float(r["rms_difference"]) for r in mine),
                          max(float(r["max_difference"]) for r in mine),
                          mine[0])
        peaks = " / ".join(
            f"{float(cell[m][2]['pd_peak']):.3f} ({1e6 * float(cell[m][2]['pd_peak_time']):.1f}) vs "
            f"{float(cell[m][2]['fem_peak']):.3f} ({1e6 * float(cell[m][2]['fem_peak_time']):.1f})"
            for m in ("K_I", "K_II"))
        name = "PD " + title
        out.append(
            f"| {label} | {runs[run]['resolution']} | {title} | {pct(cell['K_I'][0])} | "
            f"{pct(cell['K_II'][0])} | {pct(cell['K_I'][1])} | {pct(cell['K_II'][1])} | {peaks} | "
            f"{worst(checks, 'q-domain spread', name + ',')} | "
            f"{worst(checks, 'max |tip 1 - tip 2|', name + ',')} | "
            f"{worst(checks, 'max |K_II|', name)} | {float(runs[run]['wall_seconds']):.0f} s |")
    fem = runs.get("fem")
    return out, fem


def main():
    out_dir = sys.argv[1]
    print("| case | PD resolution | arrangement | RMS K_I | RMS K_II | max K_I | max K_II | "
          "peak K_I / K_II: PD vs FEM (us) | q-domain spread | tips differ | max abs(K_II)/K_I | "
          "PD wall time |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    fem_lines = []
    cases = [("1 inclined crack", "inclined_crack"), ("4 Chen", "chen"), ("3 L-plate", "l_plate")]
    cases += [(f"2 hole cracks, {os.path.basename(d).replace('_', ' = ')} deg", os.path.relpath(d, out_dir))
              for d in sorted(glob.glob(os.path.join(out_dir, "hole_cracks", "alpha_*")),
                              key=lambda d: float(d.rsplit("_", 1)[1]))]
    for label, sub in cases:
        directory = os.path.join(out_dir, sub)
        if not os.path.exists(os.path.join(directory, "metrics.csv")):
            print(f"| {label} | (not run) |||||||||||")
            continue
        rows, fem = case_rows(label, directory)
        print("\n".join(rows))
        if fem:
            fem_lines.append(f"| {label} | {fem['resolution']} | {fem['size']} | "
                             f"{float(fem['wall_seconds']):.0f} s |")
    print("\nFEM runs:\n\n| case | FEM resolution | size | wall time |\n|---|---|---|---|")
    print("\n".join(fem_lines))

    print("\nConvergence, case 1 (PD regular against the FEM run, main q-domain, 4-16 us; "
          "max over the two tips):\n")
    print("| run | RMS K_I | RMS K_II | max K_I | max K_II | RMS K_I, K_II against the refined FEM |\n"
          "|---|---|---|---|---|---|")
    for sub in ("convergence_d2e-4", "convergence_d1e-4", "inclined_crack"):
        directory = os.path.join(out_dir, sub)
        if not os.path.exists(os.path.join(directory, "metrics.csv")):
            continue
        rows, _ = read_metrics(directory)
        runs = {r["run"]: r for r in read_runs(directory)}
        mine = [r for r in rows if r["method"] == "pd_regular"]
        vals = [max(float(r[k]) for r in mine if r["mode"] == m)
                for k in ("rms_difference",) for m in ("K_I", "K_II")]
        vals += [max(float(r["max_difference"]) for r in mine if r["mode"] == m) for m in ("K_I", "K_II")]
        refined = os.path.join(out_dir, f"pd_vs_fem_refined_{sub}.txt")
        against = "-"
        if os.path.exists(refined):
            with open(refined) as f:
                lines = [l.split() for l in f.read().splitlines()[2:] if l.strip()]
            against = ", ".join(pct(max(float(l[2]) for l in lines if l[1] == m)) for m in ("K_I", "K_II"))
        print(f"| PD {runs['pd_regular']['resolution']} | " + " | ".join(pct(v) for v in vals) +
              f" | {against} |")
    for name, text in (("refined", "FEM default (0.5 mm, 0.1 mm at the tips) against one refinement "
                                   "(0.25 mm, 0.05 mm)"),
                       ("coarse", "FEM default against one coarsening (1 mm, 0.2 mm), "
                                  "fractions of the coarse run's peak")):
        file = os.path.join(out_dir, f"fem_change_{name}.txt")
        if not os.path.exists(file):
            continue
        with open(file) as f:
            lines = [l.split() for l in f.read().splitlines()[2:] if l.strip()]
        vals = [max(float(l[2]) for l in lines if l[1] == m) for m in ("K_I", "K_II")]
        vals += [max(float(l[3]) for l in lines if l[1] == m) for m in ("K_I", "K_II")]
        print(f"| {text} | " + " | ".join(pct(v) for v in vals) + " | |")


if __name__ == "__main__":
    main()
