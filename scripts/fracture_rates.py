#!/usr/bin/env python3
"""The energy a PeriDSIF run's cracks take per unit advance, window by window.

    fracture_rates.py RESULTS_DIR --g-c G --rayleigh-speed C_R [--window T]

Reads from RESULTS_DIR (a `peridsif pd` run with Crack growth/Mode = spontaneous):

  fracture_energy.csv  time,crack_length,external_work,kinetic,strain,dissipated,
                       balance_error: one row per output time;
  crack_path.csv       time,tip,x,y,speed,K_I,K_II,G,branch.

Prints one row per window of T seconds (default 1e-5), from the first output at
which the tracked crack has a length: the window's first and last output times
(us), the tracked advance over it (mm), the rise of the dissipated energy over
G_c times that advance, and of the crack_path.csv rows after its first output up
to its last with the tip at 0.1 c_R or faster: the mean speed over c_R and the
median G / G_c (G finite). '-' where a window has no advance or no such row.
--g-c is in J/m^2, --rayleigh-speed in m/s (the case file's comments give c_R).
"""
import argparse
import csv
import statistics
import sys


def read(path):
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    parser.add_argument("--g-c", type=float, required=True)
    parser.add_argument("--rayleigh-speed", type=float, required=True)
    parser.add_argument("--window", type=float, default=1e-5)
    args = parser.parse_args()
    if not (args.g_c > 0 and args.rayleigh_speed > 0 and args.window > 0):
        sys.exit("fracture_rates.py: --g-c, --rayleigh-speed and --window must be > 0")
    try:
        energy = read(args.directory + "/fracture_energy.csv")
        path = read(args.directory + "/crack_path.csv")
    except (OSError, KeyError, ValueError) as e:
        sys.exit("fracture_rates.py: cannot read the run in %s: %s" % (args.directory, e))
    start = next((k for k, row in enumerate(energy) if row["crack_length"] > 0), None)
    if start is None:
        sys.exit("fracture_rates.py: no tracked crack advance in %s" % args.directory)
    G_c, c_R = args.g_c, args.rayleigh_speed
    print("window_us advance_mm dissipated_over_Gc_advance mean_speed_over_cR median_G_over_Gc")
    k = start
    while k + 1 < len(energy):
        # the window: outputs k .. last, last the latest within T of output k
        last = k + 1
        while last + 1 < len(energy) and energy[last + 1]["time"] <= energy[k]["time"] + args.window:
            last += 1
        a, b = energy[k], energy[last]
        advance = b["crack_length"] - a["crack_length"]
        rows = [r for r in path if a["time"] < r["time"] <= b["time"]
                and r["speed"] >= 0.1 * c_R]
        G = [r["G"] / G_c for r in rows if r["G"] == r["G"]]  # not nan
        print("%.2f-%.2f %.3f %s %s %s" % (
            1e6 * a["time"], 1e6 * b["time"], 1e3 * advance,
            "%.3f" % ((b["dissipated"] - a["dissipated"]) / (G_c * advance)) if advance > 0 else "-",
            "%.3f" % (statistics.mean(r["speed"] for r in rows) / c_R) if rows else "-",
            "%.3f" % statistics.median(G) if G else "-"))
        k = last


if __name__ == "__main__":
    main()
