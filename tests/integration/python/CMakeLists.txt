# The `startrack` Python module against the CLI and startrackd: rendered frames (the 10 deg
# sensor and database: fixtures catalog_file, wide_database) and the real-sky photographs
# (STARTRACK_REALSKY_DIR; skips without them) give the same solutions as `startrack solve
# --json`; solve_from_centroids on tetra3-style (y, x) centroids of the rendered truth; and
# startrack.Monitor receiving startrackd's attitudes on the sim source.
startrack_add_python_test(NAME integration_python_rendered LABEL integration
  SCRIPT test_rendered.py FIXTURES "catalog_file;wide_database" TIMEOUT 300)
startrack_add_python_test(NAME integration_python_realsky LABEL integration
  SCRIPT test_realsky.py FIXTURES "catalog_file;wide_database" TIMEOUT 300)
startrack_add_python_test(NAME integration_python_monitor LABEL integration
  SCRIPT test_monitor.py FIXTURES "catalog_file;wide_database" TIMEOUT 300)
