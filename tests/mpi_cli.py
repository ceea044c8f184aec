#!/usr/bin/env python3
"""`peridsif pd` under mpirun (issue 11): the same pd_dsif.csv on 1, 2 and 3
processes, one used_parameters.prm and field series, and errors that stop
every process with one line and never hang.

usage: mpi_cli.py --cli PERIDSIF --mpirun MPIRUN --source SOURCE_DIR --work DIR
"""
import argparse
import re
import csv
import os
import shutil
import subprocess
import sys
import time

TIME_LIMIT = 240  # s per run: a hang fails the test instead of stalling it


def run(command, time_limit=TIME_LIMIT):
    try:
        p = subprocess.run(command, capture_output=True, text=True, timeout=time_limit)
    except subprocess.TimeoutExpired:
        raise SystemExit("FAIL (hang): " + " ".join(command))
    return p


def kill_session(sid):
    """SIGKILL every process of session @p sid (a job started with
    start_new_session) and wait until none is left. mpirun puts each rank in
    a process group of its own, so killing mpirun's group leaves the ranks
    running for a while: they went on writing checkpoints, even to the end."""
    subprocess.run(["pkill", "-KILL", "-s", str(sid)])
    deadline = time.time() + 60
    while (subprocess.run(["pgrep", "-s", str(sid)], capture_output=True).returncode == 0
           and time.time() < deadline):
        time.sleep(0.02)


def read_dsif(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [(float(r["time"]), int(r["tip"]), r["domain"], float(r["K_I"]), float(r["K_II"]))
            for r in rows]


def main():
    a = argparse.ArgumentParser()
    a.add_argument("--cli", required=True)
    a.add_argument("--mpirun", required=True)
    a.add_argument("--source", required=True)
    a.add_argument("--work", required=True)
    args = a.parse_args()
    mpirun = [args.mpirun, "--allow-run-as-root", "--oversubscribe"]
    case = os.path.join(args.source, "cross_check", "inclined_crack.prm")
    # coarse case 1 (d = 0.4 mm, delta = 1.6 mm), fields written every 2 us
    sets = ["--set", "Peridynamics/Particle spacing=4e-4", "--set", "Time/End time=6e-6",
            "--set", "DSIF/Domains=A: circle 2.4e-3 3.2e-3", "--set", "Output/Write fields=true",
            "--set", "Output/Field interval=2e-6", "--set", "Output/Progress interval=0"]
    failures = []
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)

    def runs(name, case_file, extra, labels):
        results = {}
        for label in labels:
            prefix = [] if label == "serial" else mpirun + ["-np", label[2:]]
            out = os.path.join(args.work, name + "_" + label)
            p = run(prefix + [args.cli, "pd", case_file] + extra + ["-o", out])
            if p.returncode != 0:
                failures.append(f"{name} {label}: exit {p.returncode}: {p.stderr.strip()[-400:]}")
                continue
            # one progress report: the set-up line once
            if p.stdout.count("peridsif pd:") != 1:
                failures.append(f"{name} {label}: {p.stdout.count('peridsif pd:')} set-up lines")
            results[label] = read_dsif(os.path.join(out, "pd_dsif.csv"))
            print(f"{name} {label}: {len(results[label])} rows; "
                  + next((l for l in p.stdout.splitlines() if l.startswith("peridsif pd:")), ""))
        return results

    def compare(name, results):
        # The K of N = 1, 2 and 3 processes agree to 1e-10 of the peak: rank
        # 0 computes them from the same particles in the same order on any
        # N; the fields differ at most by the force sums' round-off (a
        # ghost's place in a row), 1e-16 relative.
        if "np1" not in results:
            return
        reference = results["np1"]
        peak = max(max(abs(r[3]), abs(r[4])) for r in reference)
        for label, other in results.items():
            if label == "np1":
                continue
            if len(other) != len(reference) or any(
                    (x[0], x[1], x[2]) != (y[0], y[1], y[2]) for x, y in zip(reference, other)):
                failures.append(f"{name} {label}: other rows than np1 ({len(other)} / {len(reference)})")
                continue
            worst = max(max(abs(x[3] - y[3]), abs(x[4] - y[4])) for x, y in zip(reference, other))
            print(f"{name} {label} against np1: largest K difference {worst / peak:.3e} of the peak")
            # (the one-process run without MPI starts its stable-step estimate
            # from another random vector: with the same step count its K agree
            # to round-off too)
            if worst > 1e-10 * peak:
                failures.append(f"{name} {label}: K differ from np1 by {worst / peak:.3e} of the peak")

    # Case 1, regular particles, with the field series.
    results = runs("case1", case, sets, ["serial", "np1", "np2", "np3"])
    compare("case1", results)
    for label in results:
        out = os.path.join(args.work, "case1_" + label)
        for name in ["used_parameters.prm", "fields.xdmf", "particles.h5"]:
            if not os.path.isfile(os.path.join(out, name)):
                failures.append(f"case1 {label}: no {name}")
    # Irregular particles (Voronoi volumes from each piece's neighbourhood).
    irregular = sets[:6] + ["--set", "Output/Progress interval=0", "--set",
                            "Output/Write fields=false", "--set",
                            "Peridynamics/Arrangement=irregular"]
    compare("irregular", runs("irregular", case, irregular, ["np1", "np2", "np3"]))
    # Case 5, a prescribed running crack: each process cuts the bonds of its
    # own rows; a bond across a rank boundary is cut on both sides.
    running = os.path.join(args.source, "cross_check", "running_crack.prm")
    compare("running", runs("running", running,
                            ["--set", "Peridynamics/Particle spacing=4e-4", "--set",
                             "Time/End time=8e-6", "--set", "DSIF/Domains=A: circle 2.4e-3 3.2e-3",
                             "--set", "Output/Write fields=false", "--set",
                             "Output/Progress interval=0"],
                            ["serial", "np1", "np2", "np3"]))

    # The quasi-static analysis (dynamic relaxation): the residual's maximum
    # and the damping's two sums over the processes, so every process takes
    # the same relaxation steps. The sums' grouping and the force sums'
    # round-off send N = 2 and 3 along slightly other paths, which stop at
    # other steps (measured: 390 to 397 at the default 1e-6): their K agree
    # to the relaxation tolerance, not to round-off (1e-6 of K measured at
    # 1e-6, 1.3e-11 at 1e-12). Hence a tolerance of 1e-12 here, for the
    # 1e-10 of the peak of the other checks.
    static = sets[:6] + ["--set", "Time/Analysis=quasi-static", "--set",
                         "Time/Relaxation tolerance=1e-12", "--set",
                         "Output/Write fields=false", "--set", "Output/Progress interval=0"]
    compare("static", runs("static", case, static, ["serial", "np1", "np2", "np3"]))

    # The field series of 2 processes holds the one-process particles.
    if os.path.isfile(os.path.join(args.work, "case1_np2", "fields.xdmf")):
        a_ = open(os.path.join(args.work, "case1_serial", "fields.xdmf")).read()
        b_ = open(os.path.join(args.work, "case1_np2", "fields.xdmf")).read()
        if a_ != b_:
            failures.append("np2: fields.xdmf differs from the one-process index")

    # Checkpoints of a distributed run: rank 0 writes the one-process file
    # (global-id order); a run killed right after its first checkpoint
    # continues on the same number of processes (pd_dsif.csv byte for byte
    # that of a run that went through), on another number (to 1e-10 of the
    # peak: the sums' order changes after the restart) or without MPI.
    ck_sets = ["--set", "Peridynamics/Particle spacing=2e-4", "--set", "Time/End time=8e-6",
               "--set", "DSIF/Domains=A: circle 2.4e-3 3.2e-3", "--set",
               "Output/Progress interval=0", "--set", "Output/Write fields=false", "--set",
               "Output/Checkpoint interval=3e-6"]
    full = os.path.join(args.work, "checkpoint_full")
    p = run(mpirun + ["-np", "2", args.cli, "pd", case] + ck_sets + ["-o", full])
    if p.returncode != 0:
        failures.append(f"checkpointed run: exit {p.returncode}: {p.stderr.strip()[-300:]}")
    for label, first, again in [("2 -> 2", ["-np", "2"], mpirun + ["-np", "2"]),
                                ("2 -> 3", ["-np", "2"], mpirun + ["-np", "3"]),
                                ("2 -> none", ["-np", "2"], [])]:
        out = os.path.join(args.work, "checkpoint_" + label.replace(" ", "").replace(">", ""))
        job = subprocess.Popen(mpirun + first + [args.cli, "pd", case] + ck_sets + ["-o", out],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)
        deadline = time.time() + TIME_LIMIT
        while (not os.path.exists(os.path.join(out, "checkpoint.bin")) and job.poll() is None
               and time.time() < deadline):
            time.sleep(0.01)
        kill_session(job.pid)
        job.wait()
        p = run(again + [args.cli, "pd", case] + ck_sets + ["--restart", out])
        restarted = next((l for l in p.stdout.splitlines() if l.startswith("restarted from")), "")
        words = restarted.split()
        if p.returncode != 0 or not restarted or words[-7] == words[-5]:
            failures.append(f"checkpoint {label}: exit {p.returncode}, '{restarted}' "
                            f"(the kill must come before the end): {p.stderr.strip()[-300:]}")
            continue
        a_, b_ = read_dsif(os.path.join(full, "pd_dsif.csv")), read_dsif(os.path.join(out, "pd_dsif.csv"))
        if label == "2 -> 2":
            if open(os.path.join(full, "pd_dsif.csv"), "rb").read() != \
                    open(os.path.join(out, "pd_dsif.csv"), "rb").read():
                failures.append("checkpoint 2 -> 2: pd_dsif.csv differs from the run that went through")
            continue
        peak = max(max(abs(r[3]), abs(r[4])) for r in a_)
        if len(a_) != len(b_):
            failures.append(f"checkpoint {label}: {len(b_)} rows, not {len(a_)}")
            continue
        worst = max(max(abs(x[3] - y[3]), abs(x[4] - y[4])) for x, y in zip(a_, b_))
        print(f"checkpoint {label} ({restarted}): largest K difference {worst / peak:.3e} of the peak")
        if worst > 1e-10 * peak:
            failures.append(f"checkpoint {label}: K differ by {worst / peak:.3e} of the peak")

    # The HDF5 files written collectively hold the one-process data: the
    # coordinates exactly, each field to 1e-10 of its largest value (the
    # round-off of the force sums; measured about 1e-15).
    h5diff, h5dump = shutil.which("h5diff"), shutil.which("h5dump")
    serial_dir = os.path.join(args.work, "case1_serial")
    np3_dir = os.path.join(args.work, "case1_np3")
    if h5diff and h5dump and os.path.isfile(os.path.join(np3_dir, "fields_000003.h5")):
        p = run([h5diff, os.path.join(serial_dir, "particles.h5"),
                 os.path.join(np3_dir, "particles.h5")])
        if p.returncode != 0:
            failures.append("case1 np3: particles.h5 differs from the one-process file")
        for field in ["displacement", "velocity", "damage", "stress"]:
            a_file = os.path.join(serial_dir, "fields_000003.h5")
            dump = run([h5dump, "-d", "/" + field, "-y", "-w", "0", a_file]).stdout
            body = dump[dump.find("DATA {") + 6:]
            values = [abs(float(x)) for x in body.replace("}", " ").replace(",", " ").split()
                      if x[0] in "-0123456789"]
            delta = 1e-10 * max(values + [0.])
            p = run([h5diff, "-d", repr(delta), a_file, os.path.join(np3_dir, "fields_000003.h5"),
                     "/" + field, "/" + field])
            if p.returncode != 0:
                failures.append(f"case1 np3: {field} differs from the one-process file by more "
                                f"than {delta:.3e}: {p.stdout.strip()[-200:]}")
    else:
        failures.append("h5diff/h5dump (hdf5-tools) missing, or no field file to compare")

    # A bad input: every process stops, rank 0 says it once, non-zero exit.
    out = os.path.join(args.work, "bad")
    p = run(mpirun + ["-np", "2", args.cli, "pd", case, "--set",
                      "Peridynamics/Particle spacing=-1", "-o", out])
    lines = [l for l in p.stderr.splitlines() if l.startswith("peridsif: error:")]
    if p.returncode == 0 or len(lines) != 1 or "Particle spacing" not in lines[0]:
        failures.append(f"bad input: exit {p.returncode}, error lines {lines}")

    # An error on rank 0 alone (it writes used_parameters.prm into a folder
    # that is a file) while the others go on: it stops them all, no hang.
    blocker = os.path.join(args.work, "a_file")
    open(blocker, "w").close()
    p = run(mpirun + ["-np", "2", args.cli, "pd", case] + sets + ["-o", blocker], 120)
    lines = [l for l in p.stderr.splitlines() if l.startswith("peridsif: error:")]
    if p.returncode == 0 or len(lines) != 1:
        failures.append(f"error on one rank: exit {p.returncode}, error lines {lines}")

    # The cross-check on 2 processes: its PD runs and its FEM run on both,
    # the comparison, report and plots from rank 0; the same report as one
    # process (the scored numbers to the digits it prints).
    cc_sets = ["--set", "Peridynamics/Particle spacing=4e-4", "--set", "Time/End time=6e-6",
               "--set", "FEM/Element size=4e-3", "--set", "FEM/Tip element size=8e-4",
               "--set", "Cross check/Plots=false"]
    reports = {}
    for label, prefix in [("serial", []), ("np2", mpirun + ["-np", "2"])]:
        out = os.path.join(args.work, "cross_check_" + label)
        p = run(prefix + [args.cli, "cross-check", case] + cc_sets + ["-o", out])
        if p.returncode != 0:
            failures.append(f"cross-check {label}: exit {p.returncode}: {p.stderr.strip()[-300:]}")
            continue
        if p.stdout.count("== inclined_crack ==") != 1:
            failures.append(f"cross-check {label}: {p.stdout.count('== inclined_crack ==')} summaries")
        with open(os.path.join(out, "comparison.csv")) as f:
            reports[label] = f.read()
    if len(reports) == 2:
        # every number to 1e-9 of its column's largest (the K of both models
        # differ by round-off between 1 and 2 processes; the file has 10 digits)
        a_rows = [r.split(",") for r in reports["serial"].splitlines()]
        b_rows = [r.split(",") for r in reports["np2"].splitlines()]
        same = len(a_rows) == len(b_rows) and all(len(x) == len(y) for x, y in zip(a_rows, b_rows))
        if same:
            scale = {}
            for row in a_rows[1:]:
                for k, cell in enumerate(row):
                    try:
                        scale[k] = max(scale.get(k, 0.), abs(float(cell)))
                    except ValueError:
                        pass
            for x, y in zip(a_rows[1:], b_rows[1:]):
                for k, (u, v) in enumerate(zip(x, y)):
                    if u == v:
                        continue
                    if k in scale:
                        same = same and abs(float(u) - float(v)) <= 1e-9 * scale[k]
                    else:
                        same = same and u == v
        if not same:
            failures.append("cross-check np2: comparison.csv differs from the one-process file")

    # Spontaneous fracture (issue 10) on the glass plate at delta = 2 mm: the
    # bonds break on both pieces' sides (a flag per ghost), so the crack on 2
    # processes is the one-process crack up to round-off of the forces (the
    # sums run in another order), which the breaking amplifies: the first
    # bond breaks at the same step, the same tips are tracked, and the tips
    # end within 3 d (measured: 1.2 mm = 2.4 d after 50 mm of growth and a
    # branching; the one-process crack is symmetric about the notch to
    # round-off, the distributed one is not); the energy balance closes to
    # round-off.
    glass = os.path.join(args.source, "cross_check", "glass_branching.prm")
    glass_sets = ["--set", "Peridynamics/Particle spacing=5e-4",
                  "--set", "DSIF/Domains=A: circle 6e-3 9e-3", "--set", "Output/Progress interval=0"]
    tips = {}
    for label, prefix in [("serial", []), ("np2", mpirun + ["-np", "2"])]:
        out = os.path.join(args.work, "glass_" + label)
        p = run(prefix + [args.cli, "pd", glass] + glass_sets + ["-o", out])
        if p.returncode != 0:
            failures.append(f"glass {label}: exit {p.returncode}: {p.stderr.strip()[-400:]}")
            continue
        first = re.search(r"the first at t = ([0-9.e+-]+) s", p.stdout)
        balance = re.search(r"energy balance within ([0-9.e+-]+) %", p.stdout)
        with open(os.path.join(out, "crack_path.csv")) as f:
            rows = [l.strip().split(",") for l in f.readlines()[1:]]
        last = rows[-1][0]
        # the tips in the order of y (the two arms of the branching lie on
        # either side of the notch line; their x may differ by round-off)
        end = sorted(((float(r[2]), float(r[3])) for r in rows if r[0] == last),
                     key=lambda p: (p[1], p[0]))
        tips[label] = (first.group(1) if first else None, end,
                       float(balance.group(1)) if balance else 1.)
        print(f"glass {label}: first break {tips[label][0]} s, tips at the end {end}, "
              f"balance {tips[label][2]} %")
    if len(tips) == 2:
        (f1, e1, b1), (f2, e2, b2) = tips["serial"], tips["np2"]
        if f1 is None or f1 != f2:
            failures.append(f"glass: first break at {f1} s (1 process) and {f2} s (2)")
        if len(e1) != len(e2) or any(abs(a[0] - b[0]) > 1.5e-3 or abs(a[1] - b[1]) > 1.5e-3
                                     for a, b in zip(e1, e2)):
            failures.append(f"glass: the tips end at {e1} (1 process) and {e2} (2)")
        if max(b1, b2) > 1e-6:
            failures.append(f"glass: energy balance {b1} % and {b2} %")

    # The benchmark runs on one process: a clear refusal on 2.
    p = run(mpirun + ["-np", "2", args.cli, "benchmark"])
    lines = [l for l in p.stderr.splitlines() if l.startswith("peridsif: error:")]
    if p.returncode == 0 or len(lines) != 1 or "one process" not in lines[0]:
        failures.append(f"benchmark on 2 processes: exit {p.returncode}, error lines {lines}")

    for f in failures:
        print("FAIL:", f)
    print("mpi_cli:", "FAILED" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
