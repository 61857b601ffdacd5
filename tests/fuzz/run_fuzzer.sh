#!/bin/sh
# ctest's runner of a reader fuzz target: copies the seeds into a fresh working corpus (the
# run adds its new inputs there, never to the seeds) and runs the fuzzer on it and on the
# regression inputs (tests/fuzz/regressions/NAME: inputs that once failed).
# Usage: run_fuzzer.sh SEEDS CORPUS REGRESSIONS FUZZER [libFuzzer options...]
set -eu
seeds=$1 corpus=$2 regressions=$3 fuzzer=$4
shift 4
rm -rf "$corpus"
cp -r "$seeds" "$corpus"
exec "$fuzzer" "$@" "$corpus" "$regressions"
