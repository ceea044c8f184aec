#!/usr/bin/env python3
"""Draw the damage maps and tip histories of a PeriDSIF run with spontaneous crack growth.

    plot_crack.py RESULTS_DIR [--times T1,T2,...] [--rayleigh-speed C_R]
                  [--k-ic K] [--g-c G] [--out DIR]

Reads from RESULTS_DIR (issue 10; all quantities in SI units):

  crack_path.csv  time,tip,x,y,speed,K_I,K_II,G,branch: one row per output
                  time and tracked tip (K_I, K_II, G may be nan);
  damage_map.csv  time,x,y,damage: per output time the particles whose new
                  damage (fraction of bonds broken during the run) is > 0;
  outline.csv     x0,y0,x1,y1,kind: straight segments, kind boundary (the
                  plate) or crack (a pre-crack);
  fracture_energy.csv  (optional: runs before December 24 lack it)
                  time,crack_length,...,dissipated,...: per output time the
                  tracked crack's length and the energy its bonds took (J/m).

Writes into DIR (default RESULTS_DIR), printing each path:

  damage_map_<t>us.png  per chosen time (t in microseconds, e.g. 0045.0us):
                        the damaged particles coloured by damage, the outline,
                        the pre-cracks (thick) and the tracked crack paths up to
                        that time, one polyline per branch and tip, labelled;
  tip_speed.png         the speed of each tip against time, with c_R and
                        0.7 c_R when --rayleigh-speed is given;
  tip_K.png             K_I and K_II (MPa m^0.5) of each tip, with K_Ic;
  tip_G.png             the energy release rate G (J/m^2), with G_c;
  fracture_energy.png   when fracture_energy.csv is there: the energy the
                        broken bonds took against the tracked crack length,
                        with G_c times the length when --g-c is given.

--times takes output times in seconds (comma-separated); each picks the
nearest output time (those of crack_path.csv and damage_map.csv). Without it,
4 evenly spaced output times, the last included. --k-ic is in Pa m^0.5, --g-c
in J/m^2, --rayleigh-speed in m/s. A run without crack growth (crack_path.csv
with its header only) still gets its maps, marked 'no crack growth'.
A missing or malformed file, or a bad option value, is one line on stderr
and exit status 1.
"""
import argparse
import math
import os
import sys
import warnings

import numpy as np

PROG = "plot_crack.py"
COLUMNS = {
    "crack_path.csv": ("time", "tip", "x", "y", "speed", "K_I", "K_II", "G", "branch"),
    "damage_map.csv": ("time", "x", "y", "damage"),
    "fracture_energy.csv": ("time", "crack_length", "dissipated"),
}
OUTLINE_COLUMNS = ("x0", "y0", "x1", "y1", "kind")
DAMAGE_CMAP = "inferno_r"  # perceptual; undamaged (pale) fades into the white background
US = r"$\mu$s"


class Failure(Exception):
    """An error reported as one line on stderr, exit status 1."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and status 1, as for the files
        raise Failure(message)


def positive(name, text):
    try:
        value = float(text)
    except ValueError:
        raise Failure(f"{name}: '{text}' is not a number") from None
    if not math.isfinite(value) or value <= 0.0:
        raise Failure(f"{name}: '{text}' is not a positive finite number")
    return value


def parse_times(text):
    """The requested times (s) of --times T1,T2,...: finite, >= 0."""
    times = []
    for item in text.split(","):
        item = item.strip()
        try:
            value = float(item)
        except ValueError:
            raise Failure(f"--times: '{item}' is not a time in seconds "
                          f"(expected T1,T2,... e.g. 4.5e-5,6e-5)") from None
        if not math.isfinite(value) or value < 0.0:
            raise Failure(f"--times: '{item}' is not a finite time >= 0 (s)")
        times.append(value)
    return times


def header_of(path, f):
    line = f.readline()
    if not line.strip():
        raise Failure(f"{path}: empty file (no header)")
    return [c.strip() for c in line.strip().split(",")]


def read_numeric(path, columns):
    """The named columns of a numeric CSV file as a dict of numpy arrays."""
    try:
        with open(path, newline="") as f:
            header = header_of(path, f)
            missing = [c for c in columns if c not in header]
            if missing:
                raise Failure(f"{path}: header lacks column(s) {','.join(missing)} "
                              f"(expected {','.join(columns)})")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "input contained no data"
                data = np.loadtxt(f, delimiter=",", ndmin=2, dtype=np.float64,
                                  usecols=[header.index(c) for c in columns])
    except OSError as e:
        raise Failure(f"cannot read {path}: {e.strerror or e}") from None
    except ValueError as e:
        raise Failure(f"{path}: {' '.join(str(e).split())}") from None
    if data.size == 0:
        data = np.empty((0, len(columns)))
    return {c: data[:, i] for i, c in enumerate(columns)}


def read_outline(path):
    """(boundary segments, crack segments), each an (n, 2, 2) array in m."""
    segments = {"boundary": [], "crack": []}
    try:
        with open(path, newline="") as f:
            header = header_of(path, f)
            missing = [c for c in OUTLINE_COLUMNS if c not in header]
            if missing:
                raise Failure(f"{path}: header lacks column(s) {','.join(missing)} "
                              f"(expected {','.join(OUTLINE_COLUMNS)})")
            at = [header.index(c) for c in OUTLINE_COLUMNS]
            for number, line in enumerate(f, start=2):
                if not line.strip():
                    continue
                fields = [x.strip() for x in line.strip().split(",")]
                if len(fields) != len(header):
                    raise Failure(f"{path} line {number}: {len(fields)} fields, "
                                  f"expected {len(header)}")
                kind = fields[at[4]]
                if kind not in segments:
                    raise Failure(f"{path} line {number}: kind '{kind}' is neither "
                                  f"boundary nor crack")
                try:
                    x0, y0, x1, y1 = (float(fields[i]) for i in at[:4])
                except ValueError:
                    raise Failure(f"{path} line {number}: a coordinate is not a number") from None
                if not all(math.isfinite(v) for v in (x0, y0, x1, y1)):
                    raise Failure(f"{path} line {number}: a coordinate is not finite")
                segments[kind].append(((x0, y0), (x1, y1)))
    except OSError as e:
        raise Failure(f"cannot read {path}: {e.strerror or e}") from None
    return tuple(np.array(segments[k], dtype=float).reshape(-1, 2, 2)
                 for k in ("boundary", "crack"))


def check_path(path, c):
    for name in ("time", "tip", "x", "y", "branch"):
        if not np.all(np.isfinite(c[name])):
            raise Failure(f"{path}: column {name} has a non-finite value")
    for name in ("tip", "branch"):
        if np.any(c[name] != np.round(c[name])):
            raise Failure(f"{path}: column {name} has a non-integer value")
    c["tip"] = c["tip"].astype(np.int64)
    c["branch"] = c["branch"].astype(np.int64)


def check_damage(path, d):
    for name in ("time", "x", "y"):
        if not np.all(np.isfinite(d[name])):
            raise Failure(f"{path}: column {name} has a non-finite value")


def check_energy(path, e):
    for name in COLUMNS["fracture_energy.csv"]:
        if not np.all(np.isfinite(e[name])):
            raise Failure(f"{path}: column {name} has a non-finite value")
    if np.any(e["crack_length"] < 0.0):
        raise Failure(f"{path}: column crack_length has a negative value")


def energy_plot(plt, out, energy, g_c):
    """The energy the broken bonds took against the tracked crack length."""
    fig, ax = plt.subplots(figsize=(7.2, 4.6))
    length = energy["crack_length"] * 1e3
    ax.plot(length, energy["dissipated"], marker=".", markersize=3, linewidth=1.3,
            color=plt.get_cmap("tab10")(0), label="dissipated by the broken bonds")
    if g_c is not None and length.size:
        top = float(length.max())
        ax.plot([0.0, top], [0.0, g_c * top * 1e-3], color="0.3", linestyle="--",
                linewidth=1.2, label=f"$G_c$ x length, $G_c$ = {g_c:g} J/m$^2$")
    ax.set_xlabel("tracked crack length (mm)")
    ax.set_ylabel("energy (J/m)")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=min(0.0, float(energy["dissipated"].min()) if length.size else 0.0))
    ax.grid(True, linewidth=0.4, alpha=0.5)
    if not np.any(length > 0.0):
        ax.text(0.5, 0.5, "no crack growth", transform=ax.transAxes, ha="center",
                va="center", fontsize=12, color="0.4")
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.set_title("energy to fracture", fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=150)
    plt.close(fig)


def output_times(path, damage):
    """The sorted distinct output times of both files (near-equal ones merged)."""
    t = np.unique(np.concatenate([path["time"], damage["time"]]))
    if t.size < 2:
        return t
    tol = 1e-9 * max(abs(t[-1]), abs(t[0]))
    keep = np.concatenate([[True], np.diff(t) > tol])
    return t[keep]


def time_tolerance(times):
    return 1e-9 * max(abs(times[-1]), abs(times[0])) if times.size else 0.0


def choose_times(times, requested):
    """The output times to map: nearest to each requested one, or 4 evenly spaced."""
    if times.size == 0:
        # Neither file has a row: the outline alone, at the requested times or at 0.
        return sorted(set(requested)) if requested else [0.0]
    if requested:
        picked = [times[int(np.argmin(np.abs(times - t)))] for t in requested]
    else:
        index = np.round(np.linspace(0, times.size - 1, min(4, times.size))).astype(int)
        picked = list(times[index])
    return sorted(set(float(t) for t in picked))


def time_labels(times):
    """File-name labels in microseconds, e.g. 0045.0us, with more digits if needed."""
    for digits in (1, 2, 3, 4, 6, 9):
        labels = [f"{t * 1e6:0{5 + digits}.{digits}f}us" for t in times]
        if len(set(labels)) == len(labels):
            return labels
    return [f"{t * 1e6:.12e}us" for t in times]


def spacing_estimate(x, y):
    """The median nearest-neighbour distance of a sample of the points (m), or None."""
    n = x.size
    if n < 2:
        return None
    rng = np.random.default_rng(10)
    sample = rng.choice(n, size=min(n, 200), replace=False)
    nearest = []
    for chunk in np.array_split(sample, max(1, sample.size // 20)):
        d2 = (x[chunk, None] - x[None, :]) ** 2 + (y[chunk, None] - y[None, :]) ** 2
        d2[d2 <= 0.0] = np.inf  # the point itself and duplicates
        nearest.append(d2.min(axis=1))
    nearest = np.concatenate(nearest)
    nearest = nearest[np.isfinite(nearest)]
    return float(np.sqrt(np.median(nearest))) if nearest.size else None


def tracks(path):
    """The crack paths: {(branch, tip): indices of its rows by time}."""
    out = {}
    if path["time"].size == 0:
        return out
    order = np.lexsort((path["time"], path["tip"], path["branch"]))
    b, tp = path["branch"][order], path["tip"][order]
    cuts = np.flatnonzero((np.diff(b) != 0) | (np.diff(tp) != 0)) + 1
    for rows in np.split(order, cuts):
        out[(int(path["branch"][rows[0]]), int(path["tip"][rows[0]]))] = rows
    return out


def grew(path):
    """Whether any tracked tip moved or had a speed."""
    if path["time"].size == 0:
        return False
    if np.any(np.nan_to_num(path["speed"]) > 0.0):
        return True
    for rows in tracks(path).values():
        if np.ptp(path["x"][rows]) > 0.0 or np.ptp(path["y"][rows]) > 0.0:
            return True
    return False


def colour(plt, i, n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return cmap(i % cmap.N)


def extent(boundary, cracks, path, damage):
    """The plotted rectangle (m): the boundary's and the tips', else that of everything, with a margin."""
    if boundary.size:  # and the tips, should one have left the plate
        xs = np.concatenate([boundary[:, :, 0].ravel(), path["x"]])
        ys = np.concatenate([boundary[:, :, 1].ravel(), path["y"]])
    else:
        xs = np.concatenate([cracks[:, :, 0].ravel(), path["x"], damage["x"]])
        ys = np.concatenate([cracks[:, :, 1].ravel(), path["y"], damage["y"]])
    if xs.size == 0:
        return -1e-3, 1e-3, -1e-3, 1e-3
    x0, x1, y0, y1 = xs.min(), xs.max(), ys.min(), ys.max()
    size = max(x1 - x0, y1 - y0, 1e-6)
    m = 0.03 * size
    return x0 - m, x1 + m, y0 - m, y1 + m


def damage_map(plt, out, t, tol, growth, boundary, cracks, path, damage, box, h):
    from matplotlib.collections import LineCollection
    from matplotlib import patheffects
    from matplotlib.colors import Normalize

    x0, x1, y0, y1 = box
    w, hgt = (x1 - x0), (y1 - y0)
    ax_w = 6.0
    ax_h = ax_w * hgt / w
    if ax_h > 7.0:
        ax_h, ax_w = 7.0, 7.0 * w / hgt
    ax_h = max(ax_h, 0.8)  # a thin strip: the y range widens (equal aspect)
    left, right, bottom, top = 0.85, 1.25, 0.95, 0.55
    fig = plt.figure(figsize=(left + ax_w + right, bottom + max(ax_h, 1.8) + top))
    fw, fh = fig.get_size_inches()
    yb = bottom + (max(ax_h, 1.8) - ax_h) / 2
    ax = fig.add_axes([left / fw, yb / fh, ax_w / fw, ax_h / fh])
    cax = fig.add_axes([(left + ax_w + 0.2) / fw, yb / fh, 0.15 / fw, max(ax_h, 1.0) / fh])
    mm = 1e3
    ax.set_xlim(x0 * mm, x1 * mm)
    ax.set_ylim(y0 * mm, y1 * mm)
    ax.set_aspect("equal", adjustable="datalim")

    norm = Normalize(0.0, 1.0)
    at = np.abs(damage["time"] - t) <= tol
    n_damaged = int(np.count_nonzero(at))
    if n_damaged:
        dx, dy, dd = damage["x"][at], damage["y"][at], damage["damage"][at]
        order = np.argsort(dd, kind="stable")  # the most damaged on top
        points_per_m = ax_w * 72.0 / w
        diameter = max(1.05 * (h or 0.0) * points_per_m, 0.6)
        ax.scatter(dx[order] * mm, dy[order] * mm, c=np.clip(dd[order], 0.0, 1.0),
                   cmap=DAMAGE_CMAP, norm=norm, s=diameter ** 2, marker="o",
                   linewidths=0, rasterized=True, zorder=1)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=DAMAGE_CMAP)
    fig.colorbar(sm, cax=cax, label="damage")

    if boundary.size:
        ax.add_collection(LineCollection(boundary * mm, colors="0.15", linewidths=1.0,
                                         zorder=2, label="outline"))
    if cracks.size:
        ax.add_collection(LineCollection(cracks * mm, colors="black", linewidths=3.5,
                                         capstyle="butt", zorder=3, label="pre-crack"))

    runs = tracks(path)
    branches = sorted({b for b, _ in runs})
    stroke = [patheffects.withStroke(linewidth=3.2, foreground="white")]
    drawn = set()
    for (b, tip), rows in runs.items():
        rows = rows[path["time"][rows] <= t + tol]
        if rows.size == 0:
            continue
        c = colour(plt, branches.index(b), len(branches))
        px, py = path["x"][rows] * mm, path["y"][rows] * mm
        ax.plot(px, py, color=c, linewidth=1.6, zorder=4, path_effects=stroke,
                label=f"branch {b}" if b not in drawn else None)
        ax.plot(px[-1:], py[-1:], marker="o", markersize=3.5, color=c,
                markeredgecolor="white", markeredgewidth=0.6, zorder=5)
        ax.annotate(f"b{b}", (px[-1], py[-1]), xytext=(4, 3), textcoords="offset points",
                    fontsize=7, color=c, zorder=6, path_effects=stroke)
        drawn.add(b)

    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    title = f"damage at t = {t * 1e6:.1f} {US}"
    notes = []
    if not growth:
        notes.append("no crack growth")
    if not n_damaged:
        notes.append("no damaged particles")
    if notes:
        title += " (" + "; ".join(notes) + ")"
    ax.set_title(title, fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    if len(labels) > 8:  # many branches: the outline, the pre-crack and a count
        keep = [i for i, x in enumerate(labels) if not x.startswith("branch ")]
        handles = [handles[i] for i in keep]
        labels = [labels[i] for i in keep] + [f"{len(drawn)} branches"]
        handles.append(plt.Line2D([], [], color="tab:blue", linewidth=1.6))
    if labels:  # below the axes (loc="best" costs seconds over 10^5 points)
        fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=min(6, len(labels)),
                   frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.savefig(out, dpi=150)
    plt.close(fig)


def by_tip(path):
    """{tip: its row indices by time}."""
    out = {}
    if path["time"].size == 0:
        return out
    order = np.lexsort((path["time"], path["tip"]))
    cuts = np.flatnonzero(np.diff(path["tip"][order]) != 0) + 1
    for rows in np.split(order, cuts):
        out[int(path["tip"][rows[0]])] = rows
    return out


def tip_label(path, tip, rows):
    branches = np.unique(path["branch"][rows])
    if branches.size == 1:
        return f"tip {tip} (branch {branches[0]})"
    return f"tip {tip} (branches {','.join(str(b) for b in branches)})"


def history(plt, out, path, growth, panels, title):
    """One figure of quantities per tip vs time; panels: (column, scale, ylabel, level)."""
    tips = by_tip(path)
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.2, 2.2 + 2.4 * len(panels)),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ax, (column, scale, ylabel, level) in zip(axes, panels):
        for i, (tip, rows) in enumerate(tips.items()):
            ax.plot(path["time"][rows] * 1e6, path[column][rows] * scale, marker=".",
                    markersize=3, linewidth=1.3, color=colour(plt, i, len(tips)),
                    label=tip_label(path, tip, rows))
        for value, style, text in level:
            ax.axhline(value * scale, color="0.3", linestyle=style, linewidth=1.2, label=text)
        if column == "speed":
            ax.set_ylim(bottom=0.0)
        ax.set_ylabel(ylabel)
        ax.grid(True, linewidth=0.4, alpha=0.5)
        if not tips:
            ax.text(0.5, 0.5, "no crack growth", transform=ax.transAxes, ha="center",
                    va="center", fontsize=12, color="0.4")
        elif column in ("K_I", "K_II", "G") and not np.any(np.isfinite(path[column])):
            ax.text(0.5, 0.5, f"no {column} extracted", transform=ax.transAxes,
                    ha="center", va="center", fontsize=11, color="0.4")
    axes[-1].set_xlabel(f"time $t$ ({US})")
    if tips:
        axes[-1].set_xlim(left=min(0.0, float(path["time"].min()) * 1e6))
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:
        for hd, lb in zip(*ax.get_legend_handles_labels()):
            if lb not in labels:
                handles.append(hd)
                labels.append(lb)
    if labels:
        columns = 1 if len(labels) <= 8 else min(4, math.ceil(len(labels) / 8))
        fig.legend(handles, labels, loc="upper left",
                   bbox_to_anchor=(1.0, 0.93), fontsize=7, ncol=columns, frameon=False)
    fig.suptitle(title + ("" if growth else " (no crack growth)"), fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=150, bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    p = Parser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("results", metavar="RESULTS_DIR")
    p.add_argument("--times", help="output times to map (s), comma-separated")
    p.add_argument("--rayleigh-speed", help="the Rayleigh wave speed c_R (m/s)")
    p.add_argument("--k-ic", help="the fracture toughness K_Ic (Pa m^0.5)")
    p.add_argument("--g-c", help="the critical energy release rate G_c (J/m^2)")
    p.add_argument("--out", help="the folder of the PNG files (default RESULTS_DIR)")
    a = p.parse_args(argv)
    requested = parse_times(a.times) if a.times is not None else []
    c_r = positive("--rayleigh-speed", a.rayleigh_speed) if a.rayleigh_speed else None
    k_ic = positive("--k-ic", a.k_ic) if a.k_ic else None
    g_c = positive("--g-c", a.g_c) if a.g_c else None

    if not os.path.isdir(a.results):
        raise Failure(f"{a.results}: no such results folder")
    files = {name: os.path.join(a.results, name)
             for name in ("crack_path.csv", "damage_map.csv", "outline.csv")}
    for name, file in files.items():
        if not os.path.isfile(file):
            raise Failure(f"{file}: no such file")
    path = read_numeric(files["crack_path.csv"], COLUMNS["crack_path.csv"])
    check_path(files["crack_path.csv"], path)
    damage = read_numeric(files["damage_map.csv"], COLUMNS["damage_map.csv"])
    check_damage(files["damage_map.csv"], damage)
    boundary, cracks = read_outline(files["outline.csv"])
    energy_file = os.path.join(a.results, "fracture_energy.csv")
    energy = None
    if os.path.isfile(energy_file):
        energy = read_numeric(energy_file, COLUMNS["fracture_energy.csv"])
        check_energy(energy_file, energy)

    out_dir = a.out or a.results
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise Failure(f"cannot create {out_dir}: {e.strerror or e}") from None

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    growth = grew(path)
    if not growth:
        print(f"{PROG}: no crack growth in {files['crack_path.csv']}")
    times = output_times(path, damage)
    chosen = choose_times(times, requested)
    tol = time_tolerance(times)
    box = extent(boundary, cracks, path, damage)
    h = None
    if damage["time"].size:  # the particle spacing, from the last damaged set
        last = np.abs(damage["time"] - damage["time"].max()) <= tol
        h = spacing_estimate(damage["x"][last], damage["y"][last])
    written = []
    try:
        for t, label in zip(chosen, time_labels(chosen)):
            out = os.path.join(out_dir, f"damage_map_{label}.png")
            damage_map(plt, out, t, tol, growth, boundary, cracks, path, damage, box, h)
            written.append(out)
        speed_levels = [] if c_r is None else [
            (c_r, "-", f"$c_R$ = {c_r:g} m/s"), (0.7 * c_r, "--", r"0.7 $c_R$")]
        out = os.path.join(out_dir, "tip_speed.png")
        history(plt, out, path, growth, [("speed", 1.0, "tip speed (m/s)", speed_levels)],
                "tip speed")
        written.append(out)
        k_level = [] if k_ic is None else [(k_ic, "-", f"$K_{{Ic}}$ = {k_ic / 1e6:g} MPa m$^{{1/2}}$")]
        out = os.path.join(out_dir, "tip_K.png")
        history(plt, out, path, growth,
                [("K_I", 1e-6, r"$K_I$ (MPa m$^{1/2}$)", k_level),
                 ("K_II", 1e-6, r"$K_{II}$ (MPa m$^{1/2}$)", [])],
                "dynamic stress intensity factors")
        written.append(out)
        g_level = [] if g_c is None else [(g_c, "-", f"$G_c$ = {g_c:g} J/m$^2$")]
        out = os.path.join(out_dir, "tip_G.png")
        history(plt, out, path, growth, [("G", 1.0, r"$G$ (J/m$^2$)", g_level)],
                "energy release rate")
        written.append(out)
        if energy is not None:
            out = os.path.join(out_dir, "fracture_energy.png")
            energy_plot(plt, out, energy, g_c)
            written.append(out)
    except OSError as e:
        raise Failure(f"cannot write {out}: {e.strerror or e}") from None
    for out in written:
        print(out)


if __name__ == "__main__":
    try:
        main()
    except Failure as e:
        print(f"{PROG}: error: {' '.join(str(e).split())}", file=sys.stderr)
        sys.exit(1)
