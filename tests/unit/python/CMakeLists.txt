# The `startrack` Python module without data: extraction on synthetic frames (against the
# truth and against `startrack extract --json`), argument checks and error messages, the
# Monitor's timeout. Plain unittest, run by python3 (python/CMakeLists.txt).
startrack_add_python_test(NAME unit_python_api LABEL unit SCRIPT test_api.py TIMEOUT 120)
