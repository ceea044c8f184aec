#!/usr/bin/env bash
# Builds the sanitizer configuration (Debug, AddressSanitizer + UndefinedBehavior-
# Sanitizer) into ./build-sanitize and runs the tests labelled 'sanitize'. Any
# sanitizer report fails its test. Run after scripts/setup.sh (which installs the
# packages); .ci/run calls it after the README's test command.
set -euo pipefail
cd "$(dirname "$0")/.."

jobs=${PERIDSIF_JOBS:-$(nproc)}
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Debug -DPERIDSIF_SANITIZE=ON \
  -DPERIDSIF_BUILD_TESTS=ON > build-sanitize.log 2>&1 || { cat build-sanitize.log; exit 1; }
# Only the executables the label runs (their names: the target below).
cmake --build build-sanitize --target peridsif_sanitize_tests -j "$jobs" >> build-sanitize.log 2>&1 \
  || { tail -n 60 build-sanitize.log; exit 1; }
ctest --test-dir build-sanitize -L sanitize --output-on-failure -j "$jobs"
