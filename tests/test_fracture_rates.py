#!/usr/bin/env python3
"""scripts/fracture_rates.py on a synthetic run with known rates, and its errors.

The synthetic run: outputs every 0.5 us to 40 us; no crack before 5 us, then
one tip running at 1000 m/s (the tracked length v (t - 5 us)); the broken
bonds take 1.5 G_c per unit length up to 20.5 us and 1.2 G_c after it; G =
2 G_c in crack_path.csv, nan at every fifth row, and a second tip that stays
put with G = 100 G_c (below 0.1 c_R: not counted); c_R = 3000 m/s. The windows
of 5 us start at the first output with a length, 5.5 us: every window then
has an advance of 5 mm (the last, 35.5 to 40 us, 4.5 mm), a ratio of 1.5 (the
first three windows) or 1.2 (the others: the change falls on a window's
edge), a mean speed of 1/3 c_R and a median G of 2 G_c, each exact to the
printed digits. Errors: no tracked advance, a missing file,
a non-positive option: exit status 1 and one line on stderr.

    test_fracture_rates.py --script scripts/fracture_rates.py
"""
import argparse
import os
import subprocess
import sys
import tempfile

G_C, C_R, V = 3.8, 3000.0, 1000.0
US = 1e-6


def write_run(folder, grow=True):
    os.makedirs(folder, exist_ok=True)
    times = [k * 0.5 * US for k in range(81)]
    with open(os.path.join(folder, "fracture_energy.csv"), "w") as f:
        f.write("time,crack_length,external_work,kinetic,strain,dissipated,balance_error\n")
        for t in times:
            length = V * max(0.0, t - 5 * US) if grow else 0.0
            early = min(length, V * 15.5 * US)
            dissipated = G_C * (1.5 * early + 1.2 * (length - early))
            f.write(f"{t:.9g},{length:.9g},1,0.5,0.5,{dissipated:.9g},0\n")
    with open(os.path.join(folder, "crack_path.csv"), "w") as f:
        f.write("time,tip,x,y,speed,K_I,K_II,G,branch\n")
        for k, t in enumerate(times):
            speed = V if grow and t > 5 * US else 0.0
            g = "nan" if k % 5 == 0 else f"{2 * G_C:.9g}"
            f.write(f"{t:.9g},0,{0.05 + V * max(0.0, t - 5 * US):.9g},0,{speed:.9g},1,0,{g},0\n")
            # a second tip that never moves, its G not to be counted
            f.write(f"{t:.9g},1,0.01,0.01,0,1,0,{100 * G_C:.9g},1\n")


def run(script, *args):
    return subprocess.run([sys.executable, script, *args], capture_output=True, text=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--script", required=True)
    script = parser.parse_args().script
    failures = []

    def check(condition, what):
        if not condition:
            failures.append(what)

    with tempfile.TemporaryDirectory() as work:
        good = os.path.join(work, "good")
        write_run(good)
        r = run(script, good, "--g-c", str(G_C), "--rayleigh-speed", str(C_R), "--window", "5e-6")
        check(r.returncode == 0, "the synthetic run: exit status %d, %s" % (r.returncode, r.stderr))
        lines = r.stdout.strip().splitlines()
        check(lines and lines[0].startswith("window_us advance_mm"), "no header: %r" % r.stdout)
        rows = [line.split() for line in lines[1:]]
        check(len(rows) == 7, "7 windows from 5.5 us to 40 us expected, got %d" % len(rows))
        for k, row in enumerate(rows):
            advance, ratio, speed, G = row[1:5]
            expected_advance = "5.000" if k < 6 else "4.500"
            check(advance == expected_advance, "window %d: advance %s, %s expected" %
                  (k, advance, expected_advance))
            expected_ratio = "1.500" if k < 3 else "1.200"
            check(ratio == expected_ratio, "window %d: ratio %s, %s expected" %
                  (k, ratio, expected_ratio))
            check(speed == "0.333", "window %d: mean speed %s, 0.333 expected" % (k, speed))
            check(G == "2.000", "window %d: median G %s, 2.000 expected" % (k, G))

        still = os.path.join(work, "still")
        write_run(still, grow=False)
        errors = [
            ("no advance", [still, "--g-c", "1", "--rayleigh-speed", "1"], "no tracked crack"),
            ("missing folder", [os.path.join(work, "none"), "--g-c", "1", "--rayleigh-speed", "1"],
             "cannot read"),
            ("G_c = 0", [good, "--g-c", "0", "--rayleigh-speed", "1"], "must be > 0"),
            ("window < 0", [good, "--g-c", "1", "--rayleigh-speed", "1", "--window", "-1"],
             "must be > 0"),
        ]
        pathless = os.path.join(work, "pathless")
        write_run(pathless)
        os.remove(os.path.join(pathless, "crack_path.csv"))
        errors.append(("missing crack_path.csv",
                       [pathless, "--g-c", "1", "--rayleigh-speed", "1"], "crack_path.csv"))
        for what, args, needle in errors:
            r = run(script, *args)
            lines = r.stderr.strip().splitlines()
            check(r.returncode == 1 and len(lines) == 1 and needle in lines[0],
                  "%s: exit status %d, stderr %r" % (what, r.returncode, r.stderr))

    for f in failures:
        print("FAILED: " + f)
    print("%d failure(s)" % len(failures))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
