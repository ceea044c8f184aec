#!/usr/bin/env bash
# The full-resolution cross-checks behind the README's tables (not part of CI:
# 16.4 minutes on two cores, of which cases 1 to 4 take 3.5 and the running
# cracks of cases 5 and 6 8.8 and 1.9; see README.md). Each case at the resolution of
# CASES.md, the
# convergence of case 1 (PD at d = 0.2, 0.1, 0.05 mm against the FEM run) and
# the FEM's own change under one refinement; then the tables, into
# OUTDIR/README_table.md.
#
#   cross_check/run_full.sh [PERIDSIF] [OUTDIR]     (defaults: build/peridsif, results/full)
#
# Also the CMake target `cross_check_full`. Fields are not written (the DSIF
# histories, reports and plots are); add --set "Output/Write fields=true" to a
# line below to keep them.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
peridsif=$(realpath "${1:-$here/../build/peridsif}")
out=${2:-results/full}
mkdir -p "$out"
python=/usr/bin/python3
[ -x "$python" ] || python=python3

run() { # NAME ARGS...: one peridsif command, its log in OUTDIR/NAME.log
  local name=$1
  shift
  echo "run_full: $name ($(date -u +%H:%M:%S))"
  "$peridsif" "$@" > "$out/$name.log" 2>&1 || {
    echo "run_full: $name failed, see $out/$name.log"
    tail -n 5 "$out/$name.log"
    exit 1
  }
}
nofields=(--set "Output/Write fields=false")

run inclined_crack cross-check "$here/inclined_crack.prm" "${nofields[@]}" -o "$out/inclined_crack"
run chen cross-check "$here/chen.prm" "${nofields[@]}" -o "$out/chen"
run l_plate cross-check "$here/l_plate.prm" "${nofields[@]}" -o "$out/l_plate"
run hole_cracks cross-check "$here/hole_cracks.prm" "${nofields[@]}" -o "$out/hole_cracks"
# Running cracks (issue 9): case 5, the three speeds of its sweep, against Freund; case 6.
run running_crack cross-check "$here/running_crack.prm" "${nofields[@]}" -o "$out/running_crack"
run inclined_crack_running cross-check "$here/inclined_crack_running.prm" "${nofields[@]}" \
  -o "$out/inclined_crack_running"

# Convergence of case 1: PD (regular) at coarser spacings against the same FEM.
for d in 2e-4 1e-4; do
  run "convergence_d$d" cross-check "$here/inclined_crack.prm" "${nofields[@]}" \
    --set "Cross check/Arrangements=regular" --set "Peridynamics/Particle spacing=$d" \
    --set "Cross check/Plots=false" -o "$out/convergence_d$d"
done
# The FEM's own change: the default mesh (0.5 mm, 0.1 mm at the tips) against
# one refinement (0.25 mm, 0.05 mm) and one coarsening (1 mm, 0.2 mm).
run fem_refined fem "$here/inclined_crack.prm" "${nofields[@]}" \
  --set "FEM/Element size=2.5e-4" --set "FEM/Tip element size=5e-5" -o "$out/fem_refined"
run fem_coarse fem "$here/inclined_crack.prm" "${nofields[@]}" \
  --set "FEM/Element size=1e-3" --set "FEM/Tip element size=2e-4" -o "$out/fem_coarse"
for m in refined coarse; do
  "$peridsif" compare "$out/fem_$m/fem_dsif.csv" "$out/inclined_crack/fem_dsif.csv" \
    --window 4e-6 16e-6 > "$out/fem_change_$m.txt"
done

# The PD runs of case 1 against the refined FEM run as well.
for src in convergence_d2e-4 convergence_d1e-4 inclined_crack; do
  "$peridsif" compare "$out/fem_refined/fem_dsif.csv" "$out/$src/pd_dsif_regular.csv" \
    --window 4e-6 16e-6 > "$out/pd_vs_fem_refined_$src.txt"
done

"$python" "$here/../scripts/full_table.py" "$out" > "$out/README_table.md"
echo "run_full: done ($(date -u +%H:%M:%S)); tables in $out/README_table.md"
