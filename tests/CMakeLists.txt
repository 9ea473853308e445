include(GoogleTest)

# Adds a GoogleTest executable with a ctest label (core, render, server, web).
function(glint_add_gtest name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main glint_warnings)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

# The file the postgres fixture writes its server's URL to (tests/cluster).
set(GLINT_TEST_POSTGRES_FILE ${CMAKE_BINARY_DIR}/tests/cluster/postgres.url)
add_subdirectory(core)
add_subdirectory(protocol)
add_subdirectory(render)
add_subdirectory(cli)
add_subdirectory(repository)
add_subdirectory(server)
add_subdirectory(docker)
add_subdirectory(web)
add_subdirectory(cluster)
# libFuzzer targets (label fuzz), with GLINT_FUZZ only: they need clang.
if(GLINT_FUZZ)
  add_subdirectory(fuzz)
endif()
