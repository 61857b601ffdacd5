# integration tests: aravis
