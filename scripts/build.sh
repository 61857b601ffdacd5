#!/usr/bin/env bash
# Configures and builds startrack into BUILD_DIR (default: build/). Extra arguments go to cmake.
# BUILD_TARGET builds one target only (e.g. startrack_unit_tests); JOBS sets the parallelism.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${BUILD_DIR:-$root/build}"
jobs="${JOBS:-$(nproc)}"
cmake -S "$root" -B "$build_dir" -G Ninja "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs" ${BUILD_TARGET:+--target "$BUILD_TARGET"}
