# owned by a helper: tests of systemd
