# Checks of the repository itself (no build output needed).
find_program(GLINT_PYTHON NAMES python3 REQUIRED)
add_test(NAME repository_stands_alone_test
  COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_stands_alone.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(repository_stands_alone_test PROPERTIES LABELS core TIMEOUT 60)
