# owned by a helper: tests of daemon_config
