# `startrack` as a process: every subcommand reachable (helper executables run by exec) and
# what a one-image process loads (docs/identification.md, start-up).
startrack_add_test(NAME integration_cli_executables LABEL integration
  SOURCES executables_test.cpp TIMEOUT 60)
target_compile_definitions(integration_cli_executables PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>" STARTRACKD_BIN="$<TARGET_FILE:startrackd>")
add_dependencies(integration_cli_executables startrack startrackd)
