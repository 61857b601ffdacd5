# integration tests: daemon
