#!/usr/bin/env python3
"""The plots of spontaneous crack growth (issue 10): scripts/plot_crack.py on synthetic runs.

Writes synthetic results folders (crack_path.csv, damage_map.csv,
outline.csv) into a temporary folder and runs the script on each, as a child
process with the interpreter that runs this test:

- a run that grows and branches: a 100 x 40 mm plate with an edge pre-crack
  of 50 mm; the tip starts at 6 us, runs at 1200 m/s and at 20 us branches
  into two arms at +-20 degrees (1000 m/s); K_I, K_II and G with nan rows;
  the particles within 3 mm of the crack damaged (5 x 10^4 rows in all).
  It must write the 4 default damage maps (named by their nearest output
  times), tip_speed.png, tip_K.png, tip_G.png and (from its
  fracture_energy.csv) fracture_energy.png, each a non-trivial PNG;
  the last map must show the damage colours over much of the band, the
  first (no damage yet) far fewer coloured pixels;
- no crack growth (crack_path.csv with its header only; with --times, which
  picks the nearest output times, and --out, a new folder) and an empty run
  (both files header only): exit 0, the maps written, 'no crack growth' said;
- many tips and branches with 2 x 10^5 damage rows, within a time limit;
- the errors: a missing file (each of the three), a missing folder, bad
  --times values, a bad --rayleigh-speed, malformed files: exit status 1,
  exactly one line on stderr naming the file or the option, no PNG written.

  test_plot_crack.py --script scripts/plot_crack.py
"""
import argparse
import concurrent.futures
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

MM = 1e-3
US = 1e-6
TIMES = np.arange(21) * 2 * US  # output times 0, 2, ..., 40 us
PLATE = (100 * MM, 40 * MM)
PRECRACK = ((0.0, 20 * MM), (50 * MM, 20 * MM))


def write_outline(folder, cracks=(PRECRACK,)):
    w, h = PLATE
    corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    with open(os.path.join(folder, "outline.csv"), "w") as f:
        f.write("x0,y0,x1,y1,kind\n")
        for i in range(4):
            (x0, y0), (x1, y1) = corners[i], corners[(i + 1) % 4]
            f.write(f"{x0:.9g},{y0:.9g},{x1:.9g},{y1:.9g},boundary\n")
        for (x0, y0), (x1, y1) in cracks:
            f.write(f"{x0:.9g},{y0:.9g},{x1:.9g},{y1:.9g},crack\n")


def write_path(folder, rows):
    with open(os.path.join(folder, "crack_path.csv"), "w") as f:
        f.write("time,tip,x,y,speed,K_I,K_II,G,branch\n")
        for t, tip, x, y, v, k1, k2, g, b in rows:
            f.write(f"{t:.9g},{tip},{x:.9g},{y:.9g},{v:.9g},{k1:.9g},{k2:.9g},{g:.9g},{b}\n")


def write_damage(folder, blocks):
    """blocks: (time, x, y, damage) arrays, one per output time."""
    with open(os.path.join(folder, "damage_map.csv"), "w") as f:
        f.write("time,x,y,damage\n")
        for t, x, y, d in blocks:
            if x.size:
                np.savetxt(f, np.column_stack([np.full(x.size, t), x, y, d]),
                           delimiter=",", fmt="%.9g")


def segment_distance(px, py, a, b):
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    s = np.clip(((px - ax) * dx + (py - ay) * dy) / max(dx * dx + dy * dy, 1e-30), 0.0, 1.0)
    return np.hypot(px - ax - s * dx, py - ay - s * dy)


def branching_run(folder):
    """The synthetic run that grows and branches; returns its tip polylines."""
    write_outline(folder)
    e = 3.2e9  # PMMA-like
    rows = []
    t_start, t_branch, v0, v1 = 6 * US, 20 * US, 1200.0, 1000.0
    x_branch = PRECRACK[1][0] + v0 * (t_branch - t_start)
    arms = {1: math.radians(20.0), 2: math.radians(-20.0)}
    paths = {0: [PRECRACK[1]], 1: [], 2: []}
    for i, t in enumerate(TIMES):
        if t <= t_branch:
            x = PRECRACK[1][0] + v0 * max(0.0, t - t_start)
            v = v0 if t > t_start else 0.0
            k1 = 0.9e6 + 2.5e4 * t / US if t > 2 * US else math.nan
            k2 = 2e4 * math.sin(t / (5 * US)) if t > 2 * US else math.nan
            rows.append((t, 0, x, 20 * MM, v, k1, k2, k1 * k1 / e if k1 == k1 else math.nan, 0))
            paths[0].append((x, 20 * MM))
        else:
            for tip, angle in arms.items():
                r = v1 * (t - t_branch)
                x, y = x_branch + r * math.cos(angle), 20 * MM + r * math.sin(angle)
                k1 = math.nan if i % 5 == 0 else 1.1e6 - 1e4 * (t - t_branch) / US
                k2 = (1 if tip == 1 else -1) * 1e5
                rows.append((t, tip, x, y, v1, k1, k2,
                             (k1 * k1 + k2 * k2) / e if k1 == k1 else math.nan, tip))
                paths[tip].append((x, y))
    write_path(folder, rows)
    # fracture_energy.csv: the tracked length (the stem, then both arms) and
    # 1.4 G_c (G_c = 450 J/m^2) per unit length of it
    with open(os.path.join(folder, "fracture_energy.csv"), "w") as f:
        f.write("time,crack_length,external_work,kinetic,strain,dissipated,balance_error\n")
        for t in TIMES:
            stem = v0 * max(0.0, min(t, t_branch) - t_start)
            length = stem + 2 * v1 * max(0.0, t - t_branch)
            f.write(f"{t:.9g},{length:.9g},1,0.5,0.5,{1.4 * 450 * length:.9g},0\n")

    # Particles on a 0.25 mm grid; damaged within 3 mm of the crack grown so far.
    h = 0.25 * MM
    gx, gy = np.meshgrid(np.arange(h / 2, PLATE[0], h), np.arange(h / 2, PLATE[1], h))
    gx, gy = gx.ravel(), gy.ravel()
    blocks = []
    for t in TIMES:
        if t < 2 * US:
            continue  # no damage at t = 0: the first map is the outline alone
        segs = []
        grown = [row for row in rows if row[0] <= t + 1e-12]
        tip0 = [(r[2], r[3]) for r in grown if r[1] == 0]
        pts = [PRECRACK[1]] + tip0
        segs += list(zip(pts[:-1], pts[1:]))
        for tip in (1, 2):
            arm = [(x_branch, 20 * MM)] + [(r[2], r[3]) for r in grown if r[1] == tip]
            segs += list(zip(arm[:-1], arm[1:]))
        d = np.hypot(gx - PRECRACK[1][0], gy - PRECRACK[1][1])  # the tip zone
        for a, b in segs:
            if a != b:
                d = np.minimum(d, segment_distance(gx, gy, a, b))
        near = d < 3 * MM
        damage = np.clip(1.0 - d[near] / (3 * MM), 0.0, 1.0) ** 1.5
        keep = damage > 0
        blocks.append((t, gx[near][keep], gy[near][keep], damage[keep]))
    write_damage(folder, blocks)
    return sum(b[1].size for b in blocks)


def no_growth_run(folder, empty=False):
    write_outline(folder)
    write_path(folder, [])
    blocks = []
    if not empty:
        rng = np.random.default_rng(1)
        for t in (2 * US, 4 * US, 6 * US):
            x = PRECRACK[1][0] + rng.normal(0, 0.5 * MM, 200)
            y = PRECRACK[1][1] + rng.normal(0, 0.5 * MM, 200)
            blocks.append((t, x, y, rng.uniform(0.01, 0.3, 200)))
    write_damage(folder, blocks)


def many_tips_run(folder, n_tips=30, n_rows=200_000):
    """A fan of n_tips tips from the pre-crack's tip, each its own branch; n_rows damage rows."""
    write_outline(folder)
    rows = []
    times = TIMES[::4]
    for tip in range(n_tips):
        angle = math.radians(-70 + 140 * tip / (n_tips - 1))
        for t in times:
            r = 800.0 * t
            k = 1e6 + 1e3 * tip if tip % 3 else math.nan
            rows.append((t, tip, PRECRACK[1][0] + r * math.cos(angle),
                         PRECRACK[1][1] + r * math.sin(angle), 800.0, k, 1e4 * tip, 300.0,
                         tip // 2))
    write_path(folder, rows)
    rng = np.random.default_rng(2)
    per = n_rows // len(times)
    blocks = [(t, rng.uniform(0, PLATE[0], per), rng.uniform(0, PLATE[1], per),
               rng.uniform(0.001, 1.0, per)) for t in times]
    write_damage(folder, blocks)


def run(script, args, timeout=60):
    start = time.monotonic()
    p = subprocess.run([sys.executable, script] + args, capture_output=True, text=True,
                       timeout=timeout, env=dict(os.environ, MPLBACKEND="Agg"))
    return p, time.monotonic() - start


def pngs(folder):
    return sorted(f for f in os.listdir(folder) if f.endswith(".png")) if os.path.isdir(folder) else []


def coloured_fraction(file):
    """The fraction of pixels that are neither near-white nor grey (the damage colours),
    and the number of distinct colours."""
    import matplotlib.image

    img = matplotlib.image.imread(file)[:, :, :3].astype(float)
    spread = img.max(axis=2) - img.min(axis=2)  # 0 for white, black and greys
    rgb = np.round(img * 255).astype(np.uint32)
    packed = (rgb[:, :, 0] << 16) | (rgb[:, :, 1] << 8) | rgb[:, :, 2]
    return float(np.mean(spread > 0.15)), int(np.unique(packed).size)


class Checks:
    def __init__(self):
        self.failed = []

    def __call__(self, ok, what):
        print(("ok      " if ok else "FAILED  ") + what)
        if not ok:
            self.failed.append(what)
        return ok


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--script", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                     "..", "scripts", "plot_crack.py"))
    a = p.parse_args()
    script = os.path.abspath(a.script)
    check = Checks()
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="plot_crack_") as tmp:
        folders = {k: os.path.join(tmp, k) for k in ("branching", "none", "empty", "many")}
        for f in folders.values():
            os.makedirs(f)
        n_rows = branching_run(folders["branching"])
        no_growth_run(folders["none"])
        no_growth_run(folders["empty"], empty=True)
        many_tips_run(folders["many"])
        print(f"synthetic runs written ({n_rows} damage rows in the branching run)")

        picked = os.path.join(tmp, "picked", "sub")
        jobs = {
            "branching": [folders["branching"], "--rayleigh-speed", "1250", "--k-ic", "1.2e6",
                          "--g-c", "450"],
            "none": [folders["none"], "--rayleigh-speed", "1250", "--times", "2.9e-6, 5.5e-6,1e-3",
                     "--out", picked],
            "empty": [folders["empty"]],
            "many": [folders["many"], "--rayleigh-speed", "900", "--k-ic", "1e6"],
        }

        # The failures: each a results folder, its arguments and the text stderr must name.
        bad = {}

        def broken(name, writer, remove=None, edit=None):
            folder = os.path.join(tmp, "bad_" + name)
            os.makedirs(folder)
            writer(folder)
            if remove:
                os.remove(os.path.join(folder, remove))
            if edit:
                file, text = edit
                with open(os.path.join(folder, file), "w") as f:
                    f.write(text)
            return folder

        for file in ("crack_path.csv", "damage_map.csv", "outline.csv"):
            folder = broken("missing_" + file.split(".")[0], no_growth_run, remove=file)
            bad["missing " + file] = ([folder], file)
        bad["missing folder"] = ([os.path.join(tmp, "nowhere")], "nowhere")
        base = broken("times", no_growth_run)
        for value in ("abc", "", "1e-5,,2e-5", "-1e-6", "nan", "inf", "1e-5;2e-5"):
            bad[f"--times '{value}'"] = ([base, "--times", value], "--times")
        bad["--times=-1e-6"] = ([base, "--times=-1e-6"], "--times")
        bad["--rayleigh-speed -3"] = ([base, "--rayleigh-speed", "-3"], "--rayleigh-speed")
        bad["unknown option"] = ([base, "--colour", "red"], "--colour")
        bad["crack_path.csv without column G"] = ([broken(
            "header", no_growth_run,
            edit=("crack_path.csv", "time,tip,x,y,speed,K_I,K_II,branch\n"))], "crack_path.csv")
        bad["damage_map.csv with a word"] = ([broken(
            "word", no_growth_run,
            edit=("damage_map.csv", "time,x,y,damage\n1e-6,0.01,0.02,0.5\n1e-6,abc,0.02,0.5\n"))],
            "damage_map.csv")
        bad["crack_path.csv with a fractional tip"] = ([broken(
            "tip", no_growth_run,
            edit=("crack_path.csv", "time,tip,x,y,speed,K_I,K_II,G,branch\n"
                  "1e-6,0.5,0.05,0.02,0,nan,nan,nan,0\n"))], "crack_path.csv")
        bad["fracture_energy.csv with a negative length"] = ([broken(
            "energy", no_growth_run,
            edit=("fracture_energy.csv",
                  "time,crack_length,external_work,kinetic,strain,dissipated,balance_error\n"
                  "1e-6,-0.01,1,0.5,0.5,0,0\n"))], "fracture_energy.csv")
        bad["fracture_energy.csv without column dissipated"] = ([broken(
            "energy_header", no_growth_run,
            edit=("fracture_energy.csv", "time,crack_length\n1e-6,0\n"))], "fracture_energy.csv")
        bad["outline.csv with kind 'hole'"] = ([broken(
            "kind", no_growth_run,
            edit=("outline.csv", "x0,y0,x1,y1,kind\n0,0,0.1,0,boundary\n0,0,0,0.04,hole\n"))],
            "outline.csv")

        with concurrent.futures.ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
            good = {k: pool.submit(run, script, v) for k, v in jobs.items()}
            fails = {k: pool.submit(run, script, v[0] + ["--out", os.path.join(tmp, "out_" + str(i))])
                     for i, (k, v) in enumerate(bad.items())}
            good = {k: f.result() for k, f in good.items()}
            fails = {k: f.result() for k, f in fails.items()}

        def succeeded(name):
            (proc, seconds) = good[name]
            ok = check(proc.returncode == 0 and not proc.stderr.strip(),
                       f"{name}: exit 0, stderr empty ({seconds:.1f} s)")
            if not ok:
                print(proc.stdout + proc.stderr)
            return proc

        # The run that grows and branches: default times 0, 14, 26, 40 us.
        succeeded("branching")
        folder = folders["branching"]
        maps = [f"damage_map_{t}us.png" for t in ("0000.0", "0014.0", "0026.0", "0040.0")]
        names = maps + ["fracture_energy.png", "tip_G.png", "tip_K.png", "tip_speed.png"]
        check(pngs(folder) == sorted(names), f"branching: the PNGs {sorted(names)} (got {pngs(folder)})")
        for name in names:
            file = os.path.join(folder, name)
            size = os.path.getsize(file) if os.path.exists(file) else 0
            check(size > 20_000, f"branching: {name} is {size} bytes (> 20 kB)")
        if all(os.path.exists(os.path.join(folder, m)) for m in maps):
            first, colours_first = coloured_fraction(os.path.join(folder, maps[0]))
            last, colours_last = coloured_fraction(os.path.join(folder, maps[-1]))
            check(last > 0.02 and colours_last > 200,
                  f"branching: the last map shows the damage ({100 * last:.1f}% coloured pixels, "
                  f"{colours_last} colours)")
            check(last > 2.0 * first,
                  f"branching: the first map (no damage yet) has fewer coloured pixels "
                  f"({100 * first:.1f}% vs {100 * last:.1f}%)")
        for name in ("tip_speed.png", "tip_K.png", "tip_G.png", "fracture_energy.png"):
            file = os.path.join(folder, name)
            if os.path.exists(file):
                frac, _ = coloured_fraction(file)
                check(frac > 0.002, f"branching: {name} has coloured curves ({100 * frac:.2f}%)")

        # No crack growth (output times 2, 4, 6 us), with --times: 2.9 us -> 2 us, 5.5 us
        # and 1 ms -> 6 us, and --out a new folder; an empty run, its map at t = 0.
        for name, out, want in (
                ("none", picked, ["damage_map_0002.0us.png", "damage_map_0006.0us.png"]),
                ("empty", folders["empty"], ["damage_map_0000.0us.png"])):
            proc = succeeded(name)
            check("no crack growth" in proc.stdout, f"{name}: says 'no crack growth'")
            want = want + ["tip_G.png", "tip_K.png", "tip_speed.png"]
            check(pngs(out) == want, f"{name}: {want} in {os.path.basename(out)} (got {pngs(out)})")
            sizes = [os.path.getsize(os.path.join(out, f)) for f in pngs(out)]
            check(bool(sizes) and min(sizes) > 10_000, f"{name}: PNGs of {sizes} bytes (> 10 kB)")
        check(pngs(folders["none"]) == [], "none: nothing written into RESULTS_DIR with --out")

        # Many tips and branches, 2 x 10^5 damage rows.
        proc = succeeded("many")
        check(len(pngs(folders["many"])) == 7, f"many: 7 PNGs (got {len(pngs(folders['many']))})")
        check(good["many"][1] < 30.0, f"many: {good['many'][1]:.1f} s (< 30 s)")

        for i, (name, (proc, seconds)) in enumerate(fails.items()):
            lines = proc.stderr.splitlines()
            named = bad[name][1]
            ok = (proc.returncode == 1 and len(lines) == 1 and
                  lines[0].startswith("plot_crack.py: error: ") and named in lines[0] and
                  not pngs(os.path.join(tmp, "out_" + str(i))))
            check(ok, f"{name}: exit 1, one line naming {named}, no PNG "
                      f"(rc {proc.returncode}: {proc.stderr.strip()!r})")
    check(time.monotonic() - started < 60.0, f"the whole test in {time.monotonic() - started:.1f} s")
    if check.failed:
        print(f"{len(check.failed)} check(s) failed")
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
