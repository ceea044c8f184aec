#!/usr/bin/env bash
# Install the build into a scratch prefix, build tests/consumer against it
# with find_package(peridsif), and run it.
set -euo pipefail
build=$1 source=$2 scratch=$3
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" > /dev/null
cmake -S "$source/tests/consumer" -B "$scratch/build" -DCMAKE_BUILD_TYPE=Release \
  -Dperidsif_DIR="$scratch/prefix/lib/cmake/peridsif" > "$scratch/configure.log"
cmake --build "$scratch/build" > "$scratch/build.log"
LD_LIBRARY_PATH="$scratch/prefix/lib:${LD_LIBRARY_PATH:-}" "$scratch/build/consumer"
