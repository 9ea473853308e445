# The glint command line, driven as a user would: real files, real exit codes.
find_program(GLINT_PYTHON NAMES python3 REQUIRED)
add_test(NAME cli_test
  COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py
          --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR} Cli)
set_tests_properties(cli_test PROPERTIES LABELS core TIMEOUT 300)
# glint render needs EGL and Mesa: label render (see CliRender in test_cli.py).
add_test(NAME cli_render_test
  COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py
          --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR} CliRender)
set_tests_properties(cli_render_test PROPERTIES LABELS render TIMEOUT 300)
