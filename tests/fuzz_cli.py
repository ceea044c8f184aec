#!/usr/bin/env python3
"""Fuzzed inputs of the peridsif command-line program (issue 13).

Generates a fixed, seeded set of malformed inputs (``--set`` values, command
lines, case files, .geo and .msh files, DSIF histories, cracks, q-domains,
time steps and output folders) and runs the real program on each, as a child
process in a fresh temporary folder, with a time limit. For every malformed
input it checks:

- exit status 1, no signal (no crash or abort), no hang (the time limit);
- stderr is exactly one non-empty line, starting with "peridsif: error: ",
  that names the entry or the file (each input lists what may be named);
- nothing was written outside the output folder (-o): the temporary working
  folder stays empty, the input files stay as they were, the child's TMPDIR is
  left empty, and the source tree's `git status` and its case and mesh folders
  are unchanged.

A few valid base runs ("control" inputs) come first: they must succeed, so that
each malformed input fails because of what was broken in it, not because of
its base. Python's standard library only.

  fuzz_cli.py --cli build/peridsif --source .            # run all
  fuzz_cli.py --cli build/peridsif --source . --list     # list the inputs
  fuzz_cli.py ... --only 'msh'                           # a subset (regex on names)
"""

import argparse
import concurrent.futures
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time

SEED = 13

# Overrides that make a valid run of Chen's plate small (a few seconds), with
# q-domains that the coarse spacing accepts without warnings.
BASE = [
    "Peridynamics/Particle spacing=4e-4",
    "Time/End time=2e-6",
    "FEM/Element size=2e-3",
    "FEM/Tip element size=4e-4",
    "FEM/Degree=1",
    "Output/Write fields=false",
    "Output/Progress interval=0",
    "DSIF/Domains=A: circle 2e-3 4e-3",
    "Cross check/Plots=false",
    "Cross check/Window start=0",
    "Cross check/Freund arrival time=0",
]
# A running tip (the right one) on the same plate.
GROWTH = [
    "Crack growth/Mode=prescribed",
    "Crack growth/Tips=2",
    "Crack growth/Speed=500",
    "Crack growth/Start time=1e-6",
]


class Case:
    """One input: a command line run in a fresh folder (paths: {in}, {out})."""

    def __init__(self, name, kind, args, names, files=None, expect=1, base=True):
        self.name = name
        self.kind = kind
        self.args = args  # list of strings; '{in}' and '{out}' are substituted
        self.names = names  # the line must contain one of these (case-insensitive)
        self.files = files or {}  # relative path under {in} -> bytes, or None: a folder
        self.expect = expect  # 1: a malformed input; 0: a control run
        self.base = base


def read_source(source, relative):
    with open(os.path.join(source, relative), "rb") as f:
        return f.read()


def case_file(source, mesh="plate.geo"):
    """chen.prm with its mesh in the input folder."""
    text = read_source(source, "cross_check/chen.prm").decode()
    text = re.sub(r"set Mesh file\s*=.*", "set Mesh file       = " + mesh, text)
    return text.encode()


def chen_msh():
    """Chen's plate as a structured MSH 2.2 mesh: 0.8 mm quadrilaterals, the
    crack (y = 0, |x| <= 2.4 mm) as line elements on the grid."""
    nx, ny, h = 25, 50, 0.8e-3
    x0, y0 = -0.01, -0.02

    def node(i, j):
        return 1 + i + j * (nx + 1)

    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$PhysicalNames", "6"]
    names = [(1, 1, "bottom"), (1, 2, "right"), (1, 3, "top"), (1, 4, "left"),
             (1, 5, "crack"), (2, 6, "plate")]
    lines += ['%d %d "%s"' % n for n in names] + ["$EndPhysicalNames", "$Nodes"]
    lines.append(str((nx + 1) * (ny + 1)))
    for j in range(ny + 1):
        for i in range(nx + 1):
            lines.append("%d %.6g %.6g 0" % (node(i, j), x0 + i * h, y0 + j * h))
    lines.append("$EndNodes")
    elements = []
    for i in range(nx):
        elements.append((1, 1, node(i, 0), node(i + 1, 0)))
        elements.append((1, 3, node(nx - i, ny), node(nx - i - 1, ny)))
    for j in range(ny):
        elements.append((1, 2, node(nx, j), node(nx, j + 1)))
        elements.append((1, 4, node(0, ny - j), node(0, ny - j - 1)))
    for i in range(9, 15):  # x from -2.4 to 2.4 mm on the row y = 0
        elements.append((1, 5, node(i, 25), node(i + 1, 25)))
    for j in range(ny):
        for i in range(nx):
            elements.append((3, 6, node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)))
    lines += ["$Elements", str(len(elements))]
    for k, (etype, tag, *nodes) in enumerate(elements):
        lines.append("%d %d 2 %d %d %s" % (k + 1, etype, tag, tag, " ".join(map(str, nodes))))
    lines.append("$EndElements")
    return ("\n".join(lines) + "\n").encode()


def unknown_node(msh):
    """The mesh with its last element's first node replaced by one that does not exist."""
    lines = msh.split(b"\n")
    k = lines.index(b"$EndElements") - 1
    fields = lines[k].split(b" ")
    fields[5] = b"999999"
    lines[k] = b" ".join(fields)
    return b"\n".join(lines)


def dsif_csv(n_times=30, times=None):
    rows = ["time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed"]
    times = times if times is not None else [k * 1e-7 for k in range(n_times)]
    for t in times:
        for tip in (0, 1):
            k = 1e6 * (t * 1e6) ** 0.5
            rows.append("%.6g,%d,A,%.6g,%.6g,%.6g,%.6g,%.6g,0,0" %
                        (t, tip, k, 0.1 * k, k / 1e6, 0.1 * k / 1e6, (2 * tip - 1) * 2.4e-3))
    return ("\n".join(rows) + "\n").encode()


def parse_entries(cli):
    """(path, default, range) of every entry, from --print-parameters."""
    out = subprocess.run([cli, "--print-parameters"], capture_output=True, check=True).stdout
    entries, path, pattern = [], [], ""
    for line in out.decode().splitlines():
        s = line.strip()
        if s.startswith("subsection "):
            path.append(s[len("subsection "):])
        elif s == "end":
            path.pop()
        elif s.startswith("# range:"):
            pattern = s[len("# range:"):].strip()
        elif s.startswith("set "):
            name = s[4:].split(" =")[0]
            entries.append(("/".join(path + [name]), pattern))
    return entries


def command_for(entry):
    if entry.startswith("FEM/"):
        return "fem"
    if entry.startswith("Cross check/"):
        return "cross-check"
    if entry.startswith("Benchmark/"):
        return "benchmark"
    return "pd"


def mangle(rng, data, start, end, replacements=b"@$`~|\xff"):
    """data with one byte in [start, end) replaced by a byte that no number,
    name or keyword contains."""
    k = rng.randrange(start, end)
    return data[:k] + bytes([rng.choice(replacements)]) + data[k + 1:]


def generate(cli, source):
    rng = random.Random(SEED)
    cases = []
    prm = case_file(source)
    geo = read_source(source, "meshes/chen.geo")
    msh = chen_msh()
    inputs = {"case.prm": prm, "plate.geo": geo}

    def add(name, kind, args, names, files=None, base=True, expect=1):
        cases.append(Case(name, kind, args, names, dict(inputs, **(files or {})), expect, base))

    def sets(*assignments):
        out = []
        for a in assignments:
            out += ["--set", a]
        return out

    def add_overrides(kind, label, table, before=(), names=lambda entries: entries[:1]):
        """One input per (command, "Sub/Entry=value & Sub/Entry=value") of @p table;
        the line must name one of names(the entries' last components)."""
        for command, assignment in table:
            parts = [a.strip() for a in assignment.split("&")]
            entries = [p.split("=")[0] for p in parts]
            add("%s %s (%s)" % (label, assignment, command), kind,
                [command, "{in}/case.prm"] + sets(*before) + sets(*parts),
                names([e.split("/")[-1] for e in entries] + [e for e in entries]))

    # -- controls: the bases are valid ------------------------------------
    add("control pd", "control", ["pd", "{in}/case.prm"], [], expect=0)
    add("control fem", "control", ["fem", "{in}/case.prm"], [], expect=0)
    add("control cross-check", "control", ["cross-check", "{in}/case.prm"], [], expect=0)
    add("control pd msh", "control", ["pd", "{in}/case.prm"] + sets("Geometry/Mesh file=plate.msh"),
        [], files={"plate.msh": msh}, expect=0)
    add("control pd growth", "control", ["pd", "{in}/case.prm"] + sets(*GROWTH), [], expect=0)

    # -- --set: numeric entries with values no number pattern accepts --------
    entries = parse_entries(cli)
    numeric = [e for e, p in entries if p.startswith("[Double") or p.startswith("[Integer")]
    bad_numbers = ["", "abc", "1e400", "-1", "nan", "inf", "-inf", "1 mm", "1e", "0x1p3", "--1",
                   "1,5", "1e-6 s"]
    for k, entry in enumerate(numeric):
        for value in [bad_numbers[k % len(bad_numbers)]]:
            add("set %s=%r" % (entry, value), "set-number",
                [command_for(entry), "{in}/case.prm"] + sets(entry + "=" + value),
                [entry.split("/")[-1]])
    # Values of the right form but out of range or absurd, where that is an
    # error (huge lengths, zero sizes, steps that overflow the step count).
    absurd = [
        ("pd", "Peridynamics/Particle spacing=1e308"), ("pd", "Peridynamics/Particle spacing=0"),
        ("pd", "Peridynamics/Particle spacing=1"), ("pd", "Peridynamics/Horizon factor=1e308"),
        ("pd", "Peridynamics/Horizon factor=0.5"), ("pd", "Peridynamics/Irregularity=0.5"),
        ("pd", "Material/Young's modulus=0"), ("pd", "Material/Young's modulus=1e308"),
        ("pd", "Material/Density=0"), ("pd", "Material/Poisson's ratio=-1"),
        ("pd", "Material/Poisson's ratio=0.5"), ("pd", "Time/Time step=1e300"),
        ("pd", "Time/Time step=1e-300"), ("pd", "Time/End time=1e308"),
        ("pd", "Time/Safety factor=0"),
        ("pd", "Loads/Ramp time=0 & Loads/Time function=ramp"),
        ("fem", "FEM/Time step=1e-300"), ("fem", "Time/End time=1e308"),
        ("fem", "FEM/Element size=1e308"), ("fem", "FEM/Element size=0"),
        ("fem", "FEM/Tip element size=0"), ("fem", "FEM/Tip element size=1e-2"),
        ("fem", "FEM/Degree=0"), ("fem", "FEM/Degree=3"), ("fem", "FEM/Courant number=0"),
        ("fem", "FEM/Solver tolerance=0"), ("fem", "FEM/Solver tolerance=1"),
        ("pd", "DSIF/MLS support=0"), ("pd", "DSIF/Normalisation length=0"),
        ("pd", "DSIF/Reference stress=0"), ("pd", "DSIF/Diffraction exponent=0"),
        ("cross-check", "Cross check/Freund validity=0 & Cross check/Freund arrival time=1e-6"),
    ]
    add_overrides("set-range", "set", absurd)

    # -- --set: selections and booleans with values outside their choices ---
    choice = [e for e, p in entries if p.startswith("[Selection") or p.startswith("[Bool")
              or p.startswith("[List")]
    bad_choices = ["", "maybe", "1.5", "TRUE", "regular|irregular", "strain stress"]
    for i, entry in enumerate(choice):
        for value in [bad_choices[i % len(bad_choices)]]:
            add("set %s=%r" % (entry, value), "set-choice",
                [command_for(entry), "{in}/case.prm"] + sets(entry + "=" + value),
                [entry.split("/")[-1]])

    # -- --set: structured text entries ---------------------------------------
    structured = [
        ("pd", "Loads/Tractions=top"), ("pd", "Loads/Tractions=top: 1"),
        ("pd", "Loads/Tractions=top: a b"), ("pd", "Loads/Tractions=top: 1 2 3"),
        ("pd", "Loads/Tractions=nowhere: 0 1e6"), ("pd", "Loads/Tractions=top: nan 1e6"),
        ("pd", "Loads/Tractions=top: 1e400 0"), ("pd", "Loads/Tractions=: 0 1e6"),
        ("pd", "Loads/Tractions=top: inf 0"),
        ("pd", "Loads/Clamped edges=nowhere"), ("pd", "Loads/Fixed x edges=nowhere"),
        ("pd", "Loads/Fixed y edges=crack"), ("fem", "Loads/Clamped edges=nowhere"),
        ("pd", "Loads/Velocities=top"), ("pd", "Loads/Velocities=top: 1"),
        ("pd", "Loads/Velocities=top: a free"), ("pd", "Loads/Velocities=top: 1 2 3"),
        ("pd", "Loads/Velocities=top: nan free"), ("pd", "Loads/Velocities=top: free free"),
        ("pd", "Loads/Velocities=nowhere: 1 free"), ("pd", "Loads/Velocities=top: free 1"),
        ("pd", "Loads/Velocities=top: 1 free; top: 2 free"),
        ("pd", "Loads/Velocities=top: 1 free & Time/Analysis=quasi-static"),
        ("pd", "Loads/Velocity ramp time=0 & Loads/Velocity time function=ramp & "
               "Loads/Velocities=top: 1 free"),
        ("fem", "Loads/Velocities=top: 1 free"),
        ("pd", "Geometry/Mesh parameters=a"), ("pd", "Geometry/Mesh parameters==1"),
        ("pd", "Geometry/Mesh parameters=a=abc"), ("pd", "Geometry/Mesh parameters=zz=1"),
        ("pd", "Geometry/Mesh parameters=a=nan"), ("pd", "Geometry/Mesh parameters=a=inf"),
        ("pd", "Geometry/Mesh parameters=a=1e400"), ("pd", "Geometry/Mesh parameters=a=1, a"),
        ("pd", "Geometry/Mesh parameters=B=0"), ("pd", "Geometry/Mesh parameters=1a=1"),
        ("pd", "Geometry/Mesh parameters=H=1e308"),
        ("pd", "Geometry/Crack groups=nowhere"), ("pd", "Geometry/Crack groups=crack, crack"),
        ("pd", "Geometry/Crack groups=top"), ("pd", "Geometry/Mesh file="),
        ("pd", "Geometry/Mesh file=nowhere.geo"), ("pd", "Geometry/Mesh file=case.prm"),
        ("pd", "Geometry/Mesh file=/dev/null"), ("pd", "Geometry/Mesh file=/"),
        ("pd", "DSIF/Domains="), ("pd", "DSIF/Domains=A"), ("pd", "DSIF/Domains=A: circle"),
        ("pd", "DSIF/Domains=A: circle 1e-3"), ("pd", "DSIF/Domains=A: circle 3e-3 2e-3"),
        ("pd", "DSIF/Domains=A: circle 0 2e-3"), ("pd", "DSIF/Domains=A: circle -1e-3 2e-3"),
        ("pd", "DSIF/Domains=A: circle nan 2e-3"), ("pd", "DSIF/Domains=A: circle 2e-3 inf"),
        ("pd", "DSIF/Domains=A: circle 2e-3 1e400"), ("pd", "DSIF/Domains=A: hexagon 2e-3 3e-3"),
        ("pd", "DSIF/Domains=A: circle 2e-3 3e-3; A: circle 2e-3 4e-3"),
        ("pd", "DSIF/Domains=A: rectangle 1e-3 2e-3 3e-3"),
        ("pd", "DSIF/Domains=: circle 2e-3 3e-3"), ("pd", "DSIF/Domains=A: circle 2e-3 3e-3 x"),
        ("pd", "DSIF/Grid orders=1, 2, 3"), ("pd", "DSIF/Grid orders=0, 4, 48, 12"),
        ("pd", "DSIF/Grid orders=a, b, c, d"), ("pd", "DSIF/Grid orders=1e400, 4, 48, 12"),
        ("pd", "DSIF/Grid orders=1.5, 4, 48, 12"), ("pd", "DSIF/Grid orders=8, 4, 48, 1e9"),
        ("pd", "DSIF/Grid orders=8, 4, nan, 12"),
        ("pd", "Output/Directory="),
        ("cross-check", "Cross check/Variants=no label"),
        ("cross-check", "Cross check/Variants=a: "),
        ("cross-check", "Cross check/Variants=a: Time/End time"),
        ("cross-check", "Cross check/Variants=a: Time/End time=1e-6; a: Time/End time=2e-6"),
        ("cross-check", "Cross check/Variants=!!: Time/End time=1e-6"),
        ("cross-check", "Cross check/Variants=a: Cross check/Variants=b"),
        ("cross-check", "Cross check/Variants=a: Time/End time=abc"),
        ("cross-check", "Cross check/Variants=a: Nowhere/Entry=1"),
        ("cross-check", "Cross check/Arrangements=regular, regular"),
        ("cross-check", "Cross check/Plot interpreter= & Cross check/Plots=true"),
        ("benchmark", "Benchmark/Threads="), ("benchmark", "Benchmark/Threads=abc"),
        ("benchmark", "Benchmark/Threads=0"), ("benchmark", "Benchmark/Threads=-1"),
        ("benchmark", "Benchmark/Threads=1e400"), ("benchmark", "Benchmark/Threads=2x"),
        ("benchmark", "Benchmark/Threads=99999999999999999999"),
    ]
    # Geometry entries: the error may name the mesh file instead, or the crack.
    add_overrides("set-text", "set", structured,
                  names=lambda e: e[:1] + (["plate.geo", "crack"] if "Geometry/" in e[-1] else []))

    # -- running cracks: speeds, tips and paths -------------------------------
    growth = [
        ("pd", "Crack growth/Speed="), ("pd", "Crack growth/Speed=abc"),
        ("pd", "Crack growth/Speed=-1"), ("pd", "Crack growth/Speed=nan"),
        ("pd", "Crack growth/Speed=inf"), ("pd", "Crack growth/Speed=1e308"),
        ("fem", "Crack growth/Speed=4000"), ("pd", "Crack growth/Speed=1e-6 1; x"),
        ("pd", "Crack growth/Speed=2e-6 1; 1e-6 2"), ("pd", "Crack growth/Speed=1e-6 1 2"),
        ("pd", "Crack growth/Tips="), ("pd", "Crack growth/Tips=3"), ("pd", "Crack growth/Tips=0"),
        ("pd", "Crack growth/Tips=2, 2"), ("pd", "Crack growth/Tips=1.5"),
        ("pd", "Crack growth/Tips=-1"), ("pd", "Crack growth/Tips=1e400"),
        ("pd", "Crack growth/Path=0.1 0"), ("pd", "Crack growth/Path=abc"),
        ("pd", "Crack growth/Path=5e-3"), ("pd", "Crack growth/Path=5e-3 0, x"),
        ("fem", "Crack growth/Path=5e-3 0, 5e-3 0"),
        ("pd", "Crack growth/Path=5e-3 0, 5e-3 2e-3, 3e-3 -1e-3"),  # crosses itself
        ("fem", "Crack growth/Path=5e-3 0, 5e-3 2e-3, 3e-3 -1e-3"),
        ("pd", "Crack growth/Path=5e-3 0, 0 0"),  # back over the crack
        ("pd", "Crack growth/Path=5e-3 0, 2e-2 0"),  # out through the edge
        ("pd", "Crack growth/Path=5e-3 0; 6e-3 0"),  # two polylines for one tip
        ("pd", "Crack growth/Path=nan 0"), ("pd", "Crack growth/Start time=-1"),
        ("pd", "Time/Analysis=quasi-static"),
    ]
    add_overrides("growth", "growth", growth, before=GROWTH, names=lambda e: e[:1] + ["Crack growth"])

    # -- q-domains larger than the plate, or leaving it -------------------------
    for command in ("pd", "fem"):
        for domains in ("A: circle 2e-3 1", "A: circle 2e-3 30e-3", "A: square 4e-3 0.05",
                        "A: rectangle 2e-3 2e-3 0.1 4e-3", "A: circle 2e-3 4e-3; B: circle 5e-3 9e-3"):
            add("q-domain %s (%s)" % (domains, command), "q-domain",
                [command, "{in}/case.prm"] + sets("DSIF/Domains=" + domains),
                ["Domains", "leaves the plate"])

    # -- cracks: zero length, outside the plate, crossing its edge, self-intersecting
    for command in ("pd", "fem"):
        for params in ("a=0", "a=0.03", "a=0.011", "a=0.025, alpha=90", "a=0.0101, alpha=0"):
            add("crack %s (%s)" % (params, command), "crack",
                [command, "{in}/case.prm"] + sets("Geometry/Mesh parameters=" + params),
                ["crack", "plate.geo"])
    # A .geo of one's own: the crack a polyline of several segments.
    crack_geos = {
        "self-intersecting": "-3e-3,0; 3e-3,0; 3e-3,2e-3; 0,-2e-3",
        "outside": "0.02,0; 0.03,0",
        "crossing the edge": "0.005,0; 0.015,0",
        "zero length": "1e-3,1e-3; 1e-3,1e-3",
        "back on itself": "-3e-3,0; 3e-3,0; -1e-3,0",
        "closed": "-2e-3,0; 2e-3,0; 0,2e-3; -2e-3,0",
    }
    for label, points in crack_geos.items():
        pts = [p.split(",") for p in points.split("; ")]
        text = ["B = 0.02; H = 0.04; lc = 0.002;",
                "Point(1) = {-B/2, -H/2, 0, lc}; Point(2) = {B/2, -H/2, 0, lc};",
                "Point(3) = {B/2, H/2, 0, lc}; Point(4) = {-B/2, H/2, 0, lc};",
                "Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};",
                "Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};"]
        for k, (x, y) in enumerate(pts):
            text.append("Point(%d) = {%s, %s, 0, lc};" % (10 + k, x, y))
        if label == "closed":
            pts = pts[:-1]
            segments = [(10 + k, 10 + (k + 1) % len(pts)) for k in range(len(pts))]
        else:
            segments = [(10 + k, 11 + k) for k in range(len(pts) - 1)]
        for k, (a, b) in enumerate(segments):
            text.append("Line(%d) = {%d, %d};" % (10 + k, a, b))
        text += ['Physical Surface("plate") = {1};', 'Physical Curve("bottom") = {1};',
                 'Physical Curve("right") = {2};', 'Physical Curve("top") = {3};',
                 'Physical Curve("left") = {4};',
                 'Physical Curve("crack") = {%s};' % ", ".join(str(10 + k) for k in range(len(segments))),
                 "Mesh.Algorithm = 6; Mesh.RecombineAll = 1; Mesh.SubdivisionAlgorithm = 1;"]
        for command in ("pd", "fem"):
            add("crack %s (%s)" % (label, command), "crack",
                [command, "{in}/case.prm"] + sets("Geometry/Mesh file=crack.geo"),
                ["crack.geo"], files={"crack.geo": ("\n".join(text) + "\n").encode()})

    # -- time steps: 0 with a safety factor of 0, tiny and huge ---------------
    add_overrides("time-step", "time",
                  (("pd", "Time/Time step=1e300"), ("pd", "Time/Time step=1e-300"),
                   ("pd", "Time/End time=1e300"), ("fem", "FEM/Time step=1e-300"),
                   ("fem", "Time/End time=1e300"), ("pd", "Time/Time step=0 & Time/Safety factor=0"),
                   ("fem", "FEM/Time step=0 & FEM/Courant number=0"),
                   ("cross-check", "Time/Time step=1e-300")),
                  names=lambda e: e[:len(e) // 2])

    # -- the command line --------------------------------------------------------
    cli_cases = [
        (["pd"], ["case file"]), (["pd", "{in}/case.prm", "--set"], ["--set"]),
        (["pd", "{in}/case.prm", "-o"], ["-o"]), (["pd", "{in}/case.prm", "--threads", "0"], ["--threads"]),
        (["pd", "{in}/case.prm", "--threads", "abc"], ["--threads"]),
        (["pd", "{in}/case.prm", "--threads", "-1"], ["--threads"]),
        (["pd", "{in}/case.prm", "--threads", "2x"], ["--threads"]),
        (["pd", "{in}/case.prm", "--threads", "99999999999999999999"], ["--threads"]),
        (["pd", "{in}/case.prm", "--threads"], ["--threads"]),
        (["pd", "{in}/case.prm", "{in}/case.prm"], ["one case file"]),
        (["pd", "{in}/case.prm", "--bogus"], ["--bogus"]), (["pd", "{in}/case.prm", "--compare-only"], ["--compare-only"]),
        (["frobnicate"], ["frobnicate"]), ([""], ["command"]),
        (["pd", "{in}/case.prm", "--set", "NoSlash=1"], ["NoSlash"]),
        (["pd", "{in}/case.prm", "--set", "=1"], ["=1"]),
        (["pd", "{in}/case.prm", "--set", "Peridynamics/=1"], ["Peridynamics/"]),
        (["pd", "{in}/case.prm", "--set", "/Particle spacing=1"], ["Particle spacing"]),
        (["pd", "{in}/case.prm", "--set", "Nowhere/Entry=1"], ["Nowhere"]),
        (["pd", "{in}/case.prm", "--set", "Peridynamics/Nowhere=1"], ["Nowhere"]),
        (["pd", "{in}/case.prm", "--set", "Peridynamics/Particle spacing"], ["Particle spacing"]),
        (["pd", "{in}/case.prm", "--set", "Peridynamics/Deeper/Particle spacing=1"], ["Deeper"]),
        (["pd", "{in}/case.prm", "--set", "peridynamics/particle spacing=1e-3"], ["particle spacing"]),
        (["cross-check", "{in}/case.prm", "--compare-only"], ["{out}", "compare"]),
    ]
    for k, (args, names) in enumerate(cli_cases):
        add("cli %d: %s" % (k, " ".join(a or "''" for a in args)), "cli", args, names)

    # -- the case file: truncated, corrupted, unbalanced -------------------------
    text = prm.decode()
    blocks = [(m.start(), m.end()) for m in re.finditer(r"^subsection .*?^end\n", text, re.M | re.S)]
    for k in range(20):
        start, end = rng.choice(blocks)
        cut = rng.randrange(start + 1, end - 2)  # inside the block: no 'end' after it
        add("prm truncated at byte %d" % cut, "prm-truncated", ["pd", "{in}/case.prm"],
            ["case.prm"], files={"case.prm": prm[:cut]})
    set_lines = [m for m in re.finditer(rb"^ *set ([^=\n]+?) *= *(.*)$", prm, re.M)]
    for k in range(10):
        m = rng.choice(set_lines)
        add("prm entry name corrupted %d (%s)" % (k, m.group(1).decode()), "prm-corrupted",
            ["pd", "{in}/case.prm"], ["case.prm"],
            files={"case.prm": mangle(rng, prm, m.start(1), m.end(1))})
    numeric_lines = [m for m in set_lines if re.fullmatch(rb"[-+0-9.eE]+", m.group(2))]
    for k in range(10):
        m = rng.choice(numeric_lines)
        add("prm value corrupted %d (%s)" % (k, m.group(1).decode()), "prm-corrupted",
            ["pd", "{in}/case.prm"], ["case.prm", m.group(1).decode()],
            files={"case.prm": mangle(rng, prm, m.start(2), m.end(2), b"qZ@,;!\xff")})
    noise = bytes(rng.randrange(256) for _ in range(2048))
    material = text.index("subsection Material\n") + len("subsection Material\n")
    structural = {
        "extra end": text + "end\n",
        "missing last end": text[:text.rindex("end")],
        "unknown subsection": text + "subsection Nowhere\n  set x = 1\nend\n",
        "entry outside a subsection": text + "set Density = 5000\n",
        "garbage line": text[:material] + "  garbage line\n" + text[material:],
        "set without =": text[:material] + "  set Density\n" + text[material:],
        "set without name": text[:material] + "  set = 5\n" + text[material:],
        "subsection without name": text[:material] + "subsection\n" + text[material:],
        "end in the middle": text[:material] + "end\nend\n" + text[material:],
        "include of a missing file": "include nowhere.prm\n" + text,
        "include of itself": "include case.prm\n" + text,
        "continuation at the end": text + "subsection Material\n  set Density = 5000 \\",
        "carriage returns only": text.replace("\n", "\r"),
        "NUL bytes": text[:material] + "  set Den\0sity = 5000\n" + text[material:],
        "a 1 MB line": text[:material] + "  set Density = " + "5" * (1 << 20) + "x\n" + text[material:],
    }
    for label, body in structural.items():
        add("prm %s" % label, "prm-structure", ["pd", "{in}/case.prm"],
            ["case.prm", "nowhere.prm", "inclined_crack.geo"], files={"case.prm": body.encode("latin-1")})
    whole_files = {
        "random bytes": noise, "random bytes appended": prm + noise,
        "empty (so the default mesh, absent here)": b"",
        "the .geo as the case file": geo,
    }
    for label, body in whole_files.items():
        add("prm %s" % label, "prm-structure", ["pd", "{in}/case.prm"],
            ["case.prm", "inclined_crack.geo"], files={"case.prm": body})
    add("prm a folder", "prm-structure", ["pd", "{in}/folder.prm"], ["folder.prm"],
        files={"folder.prm": None})
    add("prm missing", "prm-structure", ["pd", "{in}/missing.prm"], ["missing.prm"])
    add("prm missing (fem)", "prm-structure", ["fem", "{in}/missing.prm"], ["missing.prm"])
    add("prm missing (cross-check)", "prm-structure", ["cross-check", "{in}/missing.prm"], ["missing.prm"])
    add("prm truncated (fem)", "prm-truncated", ["fem", "{in}/case.prm"], ["case.prm"],
        files={"case.prm": prm[:text.index("subsection FEM") + 30]})
    add("prm truncated (cross-check)", "prm-truncated", ["cross-check", "{in}/case.prm"], ["case.prm"],
        files={"case.prm": prm[:text.index("subsection Cross check") + 30]})

    # -- the .geo file: truncated, corrupted, empty, missing, a folder -----------
    gtext = geo.decode()
    first = gtext.index("DefineConstant")
    last = gtext.index('Physical Curve("crack")')
    for k in range(10):
        cut = rng.randrange(first, last)
        add("geo truncated at byte %d" % cut, "geo-truncated", ["pd", "{in}/case.prm"],
            ["plate.geo", "Loads/", "Geometry/"], files={"plate.geo": geo[:cut]})
    statements = [m for m in re.finditer(rb"^(Point|Line|Curve Loop|Plane Surface|Physical)[^\n]*", geo, re.M)]
    for k in range(10):
        # Outside the quotes: a group renamed that the case does not use is still valid.
        m = rng.choice(statements)
        end = m.start() + (m.group(0).find(b'"') % (len(m.group(0)) + 1))
        add("geo corrupted %d (%s)" % (k, m.group(0).decode()[:30]), "geo-corrupted",
            ["pd", "{in}/case.prm"], ["plate.geo", "Loads/", "Geometry/"],
            files={"plate.geo": mangle(rng, geo, m.start(), end)})
    for command in ("pd", "fem"):
        for label, files in (("empty", {"plate.geo": b""}), ("random bytes", {"plate.geo": noise}),
                             ("a folder", {"plate.geo": None}), ("missing", {"plate.geo": b"//"}),
                             ("includes itself", {"plate.geo": b'Include "plate.geo";\n' + geo}),
                             ("no plate", {"plate.geo": geo.replace(b'Surface("plate")', b'Surface("slab")')})):
            args = [command, "{in}/case.prm"]
            if label == "missing":
                args += sets("Geometry/Mesh file=absent.geo")
            add("geo %s (%s)" % (label, command), "geo-structure", args,
                ["plate.geo", "absent.geo"], files=files)

    # -- the .msh file: truncated, corrupted, impossible counts ------------------
    mtext = msh.decode()
    for k in range(10):
        cut = rng.randrange(1, mtext.index("$EndElements"))
        add("msh truncated at byte %d" % cut, "msh-truncated",
            ["pd", "{in}/case.prm"] + sets("Geometry/Mesh file=plate.msh"), ["plate.msh"],
            files={"plate.msh": msh[:cut]})
    body_start = mtext.index("$Nodes")
    for k in range(8):
        add("msh corrupted %d" % k, "msh-corrupted",
            ["pd", "{in}/case.prm"] + sets("Geometry/Mesh file=plate.msh"), ["plate.msh"],
            files={"plate.msh": mangle(rng, msh, body_start, len(msh) - 20, b"@$\xff")})
    n_elements = mtext.split("$Elements\n")[1].split("\n")[0]
    msh_variants = {
        "empty": b"",
        "random bytes": noise,
        "format 9.9": msh.replace(b"2.2 0 8", b"9.9 0 8"),
        "binary flag": msh.replace(b"2.2 0 8", b"2.2 1 8"),
        "unknown node": unknown_node(msh),
        "element count too large": msh.replace(b"$Elements\n" + n_elements.encode(), b"$Elements\n999999999999"),
        "negative node count": msh.replace(b"$Nodes\n1326", b"$Nodes\n-5"),
        "no plate": msh.replace(b'"plate"', b'"slab"'),
        "no crack group": msh.replace(b'"crack"', b'"slit"'),
    }
    for label, body in msh_variants.items():
        add("msh %s" % label, "msh-structure",
            ["pd", "{in}/case.prm"] + sets("Geometry/Mesh file=plate.msh"), ["plate.msh"],
            files={"plate.msh": body})
    add("msh with Mesh parameters", "msh-structure",
        ["pd", "{in}/case.prm"] + sets("Geometry/Mesh file=plate.msh", "Geometry/Mesh parameters=a=1e-3"),
        ["plate.msh", "Mesh parameters"], files={"plate.msh": msh})

    # -- DSIF histories for compare ---------------------------------------------
    csv = dsif_csv()
    histories = {
        "empty": b"", "header only": csv.split(b"\n")[0] + b"\n", "random bytes": noise,
        "truncated row": csv[:len(csv) // 2 + 7], "a field not a number": csv.replace(b",A,", b",A,x", 1),
        "nan": csv.replace(b"0,0,A,0", b"nan,0,A,0", 1), "missing column": csv.replace(b",0,0\n", b",0\n", 3),
        "times decreasing": dsif_csv(times=[3e-7, 2e-7, 1e-7]),
        "one time only": dsif_csv(times=[1e-7]),
    }
    for label, body in histories.items():
        add("compare %s" % label, "compare", ["compare", "{in}/ref.csv", "{in}/other.csv"],
            ["other.csv"], files={"ref.csv": csv, "other.csv": body}, base=False)
        add("compare %s (reference)" % label, "compare", ["compare", "{in}/ref.csv", "{in}/other.csv"],
            ["ref.csv"], files={"ref.csv": body, "other.csv": csv}, base=False)
    for label, window in (("nan", ["nan", "1e-6"]), ("reversed", ["2e-6", "1e-6"]),
                          ("outside", ["1", "2"]), ("one time", ["1e-6"])):
        add("compare window %s" % label, "compare",
            ["compare", "{in}/ref.csv", "{in}/other.csv", "--window"] + window,
            ["window"], files={"ref.csv": csv, "other.csv": csv}, base=False)

    # -- output folders that cannot be written ----------------------------------
    for command in ("pd", "fem", "cross-check"):
        for target in ("/etc/passwd/x", "{in}/case.prm/x", "{in}/case.prm"):
            add("output %s (%s)" % (target, command), "output",
                [command, "{in}/case.prm", "-o", target], [target.replace("{in}/", "")])
        add("output Directory through a file (%s)" % command, "output",
            [command, "{in}/case.prm", "--set", "Output/Directory={in}/case.prm/x", "-o", ""],
            ["case.prm/x", "-o"])
    add("output Directory through a file, no -o", "output",
        ["pd", "{in}/case.prm", "--set", "Output/Directory={in}/case.prm/x"], ["case.prm/x"])
    return cases


def listing(folder):
    """Every path under @p folder with its size and modification time."""
    result = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = os.path.join(root, name)
            try:
                st = os.lstat(path)
                result[os.path.relpath(path, folder)] = (st.st_size, st.st_mtime_ns)
            except OSError:
                result[os.path.relpath(path, folder)] = None
    return result


def run_case(case, cli, source, timeout, keep):
    top = tempfile.mkdtemp(prefix="peridsif_fuzz_")
    folders = {k: os.path.join(top, k) for k in ("in", "cwd", "tmp")}
    for f in folders.values():
        os.makedirs(f)
    out = os.path.join(top, "out")
    for relative, body in case.files.items():
        path = os.path.join(folders["in"], relative)
        if body is None:
            os.makedirs(path)
        else:
            with open(path, "wb") as f:
                f.write(body)
    subst = lambda a: a.replace("{in}", folders["in"]).replace("{out}", out)
    args = [subst(a) for a in case.args]
    # The base overrides and -o go right after the case file, so that an
    # option at the end that lacks its value stays at the end.
    extra = []
    if case.base and args and args[0] in ("pd", "fem", "cross-check", "benchmark"):
        for b in BASE:
            extra += ["--set", b]
    if "-o" not in args and case.kind != "compare" and "Output/Directory=" not in " ".join(args) \
            and args[:1] != ["benchmark"]:
        extra += ["-o", out]
    split = 2 if len(args) >= 2 and not args[1].startswith("-") else 1
    args = args[:split] + extra + args[split:]
    watched = [os.path.join(source, d) for d in ("cross_check", "meshes")]
    before = {"in": listing(folders["in"]), "watched": [listing(w) for w in watched]}
    env = dict(os.environ, TMPDIR=folders["tmp"])
    start = time.monotonic()
    problems = []
    try:
        p = subprocess.run([cli] + args, cwd=folders["cwd"], env=env, capture_output=True,
                           timeout=timeout)
        status, err = p.returncode, p.stderr
    except subprocess.TimeoutExpired as e:
        status, err = None, e.stderr or b""
        problems.append("hang: no exit within %g s" % timeout)
    seconds = time.monotonic() - start
    text = err.decode("utf-8", "replace")
    lines = [l for l in text.splitlines() if l.strip()]
    if status is not None and status < 0:
        problems.append("killed by signal %d" % -status)
    elif status is not None and status != case.expect:
        problems.append("exit status %d, expected %d" % (status, case.expect))
    if case.expect == 1:
        if len(lines) != 1:
            problems.append("%d lines on stderr, expected 1" % len(lines))
        elif not lines[0].startswith("peridsif: error: "):
            problems.append("stderr does not start with 'peridsif: error: '")
        names = [subst(n) for n in case.names]
        if lines and not any(n.lower() in lines[-1].lower() for n in names):
            problems.append("the message names none of %s" % names)
    # Nothing outside the output folder.
    if os.listdir(folders["cwd"]):
        problems.append("wrote into the working folder: %s" % sorted(os.listdir(folders["cwd"])))
    if os.listdir(folders["tmp"]):
        problems.append("left files in TMPDIR: %s" % sorted(os.listdir(folders["tmp"])))
    if listing(folders["in"]) != before["in"]:
        problems.append("changed the input folder")
    if [listing(w) for w in watched] != before["watched"]:
        problems.append("changed the source tree's cross_check/ or meshes/")
    extra = set(os.listdir(top)) - {"in", "cwd", "tmp", "out"}
    if extra:
        problems.append("wrote beside the output folder: %s" % sorted(extra))
    if not keep:
        shutil.rmtree(top, ignore_errors=True)
    return case, status, seconds, lines, problems, top


def git_status(source):
    try:
        return subprocess.run(["git", "-C", source, "status", "--porcelain", "--ignored=no"],
                              capture_output=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cli", required=True, help="the peridsif program")
    parser.add_argument("--source", required=True, help="the source tree (case files, meshes)")
    parser.add_argument("--jobs", type=int, default=int(os.environ.get("PERIDSIF_FUZZ_JOBS", "2")))
    parser.add_argument("--timeout", type=float, default=30., help="seconds per input")
    parser.add_argument("--only", help="a regular expression: run the inputs whose 'kind name' matches")
    parser.add_argument("--list", action="store_true", help="list the inputs and stop")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folders")
    parser.add_argument("--verbose", action="store_true", help="print every input's line")
    a = parser.parse_args()
    cli, source = os.path.abspath(a.cli), os.path.abspath(a.source)
    cases = generate(cli, source)
    malformed = [c for c in cases if c.expect == 1]
    if a.only:
        cases = [c for c in cases if re.search(a.only, c.kind + " " + c.name)]
    if a.list:
        for c in cases:
            print("%-14s %s" % (c.kind, c.name))
        print("%d inputs (%d malformed)" % (len(cases), sum(c.expect == 1 for c in cases)))
        return 0
    git_before = git_status(source)
    start = time.monotonic()
    failures, kinds = [], {}
    with concurrent.futures.ThreadPoolExecutor(max(1, a.jobs)) as pool:
        futures = [pool.submit(run_case, c, cli, source, a.timeout, a.keep) for c in cases]
        for f in concurrent.futures.as_completed(futures):
            case, status, seconds, lines, problems, top = f.result()
            kinds.setdefault(case.kind, [0, 0])[0] += 1
            if problems:
                kinds[case.kind][1] += 1
                failures.append(case)
                print("FAIL %s (%.1f s, exit %s): %s\n     args: %s\n     stderr: %s" %
                      (case.name, seconds, status, "; ".join(problems), case.args,
                       " | ".join(lines)[:600]), flush=True)
            elif a.verbose:
                print("ok   %s (%.1f s): %s" % (case.name, seconds, (lines or [""])[-1][:300]), flush=True)
    if git_status(source) != git_before:
        print("FAIL: the source tree's git status changed during the run")
        failures.append(None)
    elapsed = time.monotonic() - start
    print("\n%-16s %6s %6s" % ("kind", "inputs", "failed"))
    for kind in sorted(kinds):
        print("%-16s %6d %6d" % (kind, kinds[kind][0], kinds[kind][1]))
    print("fuzz_cli: %d inputs (%d malformed, %d controls), %d failed, %.0f s with %d jobs" %
          (len(cases), sum(c.expect == 1 for c in cases), sum(c.expect == 0 for c in cases),
           len(failures), elapsed, a.jobs))
    if not a.only and len(malformed) < 300:
        print("fuzz_cli: fewer than 300 malformed inputs (%d)" % len(malformed))
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
