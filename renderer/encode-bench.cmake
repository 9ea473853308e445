# The encode benchmark: include() this from bench/CMakeLists.txt (after renderer/ is added, so
# that glint_renderer exists):
#
#   include(${PROJECT_SOURCE_DIR}/renderer/encode-bench.cmake)
#
# encode_bench   the harness (bench/encode_bench.cpp; renders nothing, links glint_renderer)
# bench-encode   runs it (about 30 s on 2 cores) and rewrites the encode-bench section of
#                docs/performance.md
# encode_bench_smoke (with GLINT_BUILD_TESTS, label render)
#                one repetition on a small frame, written into the build tree; no timing asserted
add_executable(encode_bench ${PROJECT_SOURCE_DIR}/bench/encode_bench.cpp)
target_link_libraries(encode_bench PRIVATE glint_renderer glint_warnings)
target_compile_definitions(encode_bench PRIVATE
  GLINT_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  GLINT_LIBWEBP_VERSION="${GLINT_LIBWEBP_VERSION}"
  GLINT_OIIO_VERSION="${GLINT_OIIO_VERSION}")

file(RELATIVE_PATH glint_encode_bench_build_dir "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}")
if(glint_encode_bench_build_dir STREQUAL "" OR glint_encode_bench_build_dir MATCHES "^\\.\\.")
  set(glint_encode_bench_build_dir "${PROJECT_BINARY_DIR}")
endif()

add_custom_target(bench-encode
  COMMAND encode_bench
          --markdown "${PROJECT_SOURCE_DIR}/docs/performance.md"
          --command "cmake --build ${glint_encode_bench_build_dir} --target bench-encode"
  DEPENDS encode_bench
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Encode benchmark: WebP, JPEG and PNG on a synthetic frame -> docs/performance.md")

if(GLINT_BUILD_TESTS)
  add_test(NAME encode_bench_smoke
           COMMAND encode_bench --quick
                   --markdown "${CMAKE_CURRENT_BINARY_DIR}/smoke/encode/performance.md")
  set_tests_properties(encode_bench_smoke PROPERTIES LABELS render)
endif()
