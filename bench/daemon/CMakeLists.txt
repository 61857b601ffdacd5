# benchmarks: daemon
