# owned by a helper: tests of plugins
