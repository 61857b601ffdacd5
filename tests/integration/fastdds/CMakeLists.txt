# integration tests: fastdds
