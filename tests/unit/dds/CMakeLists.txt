# owned by a helper: tests of dds
