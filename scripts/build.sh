#!/usr/bin/env bash
# Configures and builds startrack into BUILD_DIR (default: build/). Extra arguments go to cmake.
# BUILD_TARGET builds one target only (e.g. startrack_unit_tests); JOBS sets the parallelism.
# When ccache is installed (not a dependency: scripts/setup.sh does not install it) compiles go
# through it, unless CMAKE_CXX_COMPILER_LAUNCHER says otherwise: rebuilds of a second clone or
# of the sanitizer tree then reuse what is unchanged.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${BUILD_DIR:-$root/build}"
jobs="${JOBS:-$(nproc)}"
if command -v ccache >/dev/null 2>&1; then
  export CMAKE_CXX_COMPILER_LAUNCHER="${CMAKE_CXX_COMPILER_LAUNCHER:-ccache}"
  export CMAKE_C_COMPILER_LAUNCHER="${CMAKE_C_COMPILER_LAUNCHER:-ccache}"
fi
cmake -S "$root" -B "$build_dir" -G Ninja "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs" ${BUILD_TARGET:+--target "$BUILD_TARGET"}
