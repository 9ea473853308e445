# libFuzzer targets (docs/fuzzing.md), built with -DGLINT_FUZZ=ON by clang; every library of the
# build carries ASan, UBSan and libFuzzer's coverage instrumentation (root CMakeLists.txt).
#
# Seeds are generated at build time by make_seeds.py (from docs/protocol.md, examples/, server's
# openapi.json and a few hand-made files) into seeds/<target>/ with a dictionary
# seeds/<target>.dict; crashes found are committed in regressions/<target>/. Each target is a
# ctest test (label fuzz) that replays its regressions, then fuzzes for a few seconds starting
# from its seeds (run_fuzzer.py).
find_program(GLINT_PYTHON NAMES python3 REQUIRED)

set(GLINT_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)
file(GLOB GLINT_FUZZ_EXAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*.json)
add_custom_command(
  OUTPUT ${GLINT_FUZZ_SEEDS}/.stamp
  COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py --source ${PROJECT_SOURCE_DIR}
          --out ${GLINT_FUZZ_SEEDS}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${PROJECT_SOURCE_DIR}/docs/protocol.md
          ${PROJECT_SOURCE_DIR}/server/openapi.json ${GLINT_FUZZ_EXAMPLES}
  COMMENT "Seed corpora of the fuzz targets (tests/fuzz/make_seeds.py)")
add_custom_target(fuzz_seeds DEPENDS ${GLINT_FUZZ_SEEDS}/.stamp)
# Every fuzz target and the seeds: cmake --build BUILD --target fuzzers
add_custom_target(fuzzers)
add_dependencies(fuzzers fuzz_seeds)

# How long each test fuzzes (the regressions and seeds are replayed first, whatever this is).
set(GLINT_FUZZ_SECONDS 5 CACHE STRING "Seconds each fuzz test fuzzes after replaying its inputs")

# glint_add_fuzzer(NAME MAX_LEN LIBRARIES... [FLAGS libFuzzer flags...]): tests/fuzz/NAME.cpp,
# fed inputs of at most MAX_LEN bytes; FLAGS replace the memory limit (-rss_limit_mb=2048).
function(glint_add_fuzzer name max_len)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "FLAGS")
  if(NOT arg_FLAGS)
    set(arg_FLAGS -rss_limit_mb=2048)
  endif()
  add_executable(${name} ${name}.cpp fuzz_util.h)
  target_link_libraries(${name} PRIVATE ${arg_UNPARSED_ARGUMENTS} glint_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
  add_test(NAME ${name}
    COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.py
            --fuzzer $<TARGET_FILE:${name}>
            --seeds ${GLINT_FUZZ_SEEDS}/${name}
            --regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
            --work ${CMAKE_CURRENT_BINARY_DIR}/work/${name}
            --seconds ${GLINT_FUZZ_SECONDS}
            -- -max_len=${max_len} ${arg_FLAGS} -timeout=60
               -dict=${GLINT_FUZZ_SEEDS}/${name}.dict)
  # The leaks of libraries that are not Glint's (lsan.supp says which and why) are suppressed;
  # ASAN_OPTIONS and UBSAN_OPTIONS come from the caller (scripts/test.sh).
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 600
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endfunction()

glint_add_fuzzer(fuzz_document 65536 glint_protocol glint_core)
glint_add_fuzzer(fuzz_op 16384 glint_protocol glint_core)
glint_add_fuzzer(fuzz_client_message 16384 glint_protocol glint_core)
# The OBJ and image targets take the server's limits (session.h), as its upload routes do.
glint_add_fuzzer(fuzz_obj 16384 glint_server glint_renderer glint_protocol glint_core)
# layerFromImage is the server's (exports.h); zlib recomputes mutated PNGs' CRCs.
find_package(ZLIB REQUIRED)
# Under ASan the process keeps the memory of the large pixel buffers it freed (at 2.2 GB of RSS
# the live heap was 55 MB), so RSS is no measure of a leak here: the target is stopped by any one
# allocation of 512 MB or more instead (a 4096 x 4096 upload needs 268 MB at most; OpenEXR's
# 2 GB header string, fixed in c088718, would have been one).
glint_add_fuzzer(fuzz_image 65536 glint_server glint_renderer glint_core ZLIB::ZLIB
                 FLAGS -rss_limit_mb=4096 -malloc_limit_mb=512)
glint_add_fuzzer(fuzz_rest 65536 glint_server glint_renderer glint_protocol glint_core)
# It serves the studio's static files from the source tree, as `glint serve` does.
target_compile_definitions(fuzz_rest PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
