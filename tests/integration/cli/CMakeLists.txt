# `startrack` as a process: every subcommand reachable (helper executables run by exec) and
# what a one-image process loads (docs/identification.md, start-up).
startrack_add_test(NAME integration_cli_executables LABEL integration
  SOURCES executables_test.cpp TIMEOUT 60)
target_compile_definitions(integration_cli_executables PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>" STARTRACKD_BIN="$<TARGET_FILE:startrackd>")
add_dependencies(integration_cli_executables startrack startrackd)
# `startrack simulate --motion ship` and the INS file it writes beside the frames (issue 15).
startrack_add_test(NAME integration_cli_simulate_ins LABEL integration
  SOURCES simulate_ins_test.cpp LIBS startrack_ins_file nlohmann_json::nlohmann_json
  TIMEOUT 120)
target_compile_definitions(integration_cli_simulate_ins PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_cli_simulate_ins startrack)
