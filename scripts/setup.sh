#!/usr/bin/env bash
# Installs the Debian packages PeriDSIF needs (when missing) and builds it in
# Release into ./build: the library and the program, and with --tests the
# test suite and everything else too. Safe to run again: it only does what is
# left to do.
#
#   bash scripts/setup.sh            # the program, build/peridsif
#   bash scripts/setup.sh --tests    # everything ctest runs
set -euo pipefail
cd "$(dirname "$0")/.."
targets=(--target peridsif-cli)
for arg in "$@"; do
  case "$arg" in
    --tests) targets=() ;;
    *) echo "setup: unknown option '$arg' (use --tests to build the test suite too)" >&2; exit 2 ;;
  esac
done

packages=(cmake g++ make libdeal.ii-dev gmsh libgmsh-dev libeigen3-dev libgtest-dev
          numdiff hdf5-tools python3-matplotlib procps)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || true
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_type=${PERIDSIF_BUILD_TYPE:-Release}
cmake -S . -B build -DCMAKE_BUILD_TYPE="$build_type" > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j "$(nproc)" "${targets[@]}" >> build.log 2>&1 || { tail -n 60 build.log; exit 1; }
echo "setup: built $(build/peridsif --help > /dev/null && echo build/peridsif) ($build_type)"
