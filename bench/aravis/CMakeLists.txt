# benchmarks: aravis
