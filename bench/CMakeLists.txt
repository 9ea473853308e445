# Benchmarks: they produce the measured numbers in docs/performance.md. They are not tests (times
# on a shared machine are noisy); the smoke test below only checks that the harness still runs.
#
# fit_bench is a small harness of its own rather than a Google Benchmark binary: what it reports
# (error against the true shape, medians of Ceres' own solve time, targets met or not, the SVG)
# does not fit Google Benchmark's one-time-per-row model.
add_executable(fit_bench fit_bench.cpp)
# Ceres only to say which sparse backend SPARSE_NORMAL_CHOLESKY really runs on (fit.cpp falls
# back to DENSE_QR without one).
target_link_libraries(fit_bench PRIVATE glint_core Ceres::ceres glint_warnings)
file(RELATIVE_PATH glint_bench_build_dir "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}")
if(glint_bench_build_dir STREQUAL "" OR glint_bench_build_dir MATCHES "^\\.\\.")
  set(glint_bench_build_dir "${PROJECT_BINARY_DIR}")
endif()
set(glint_bench_command "cmake --build ${glint_bench_build_dir} --target bench-core")
target_compile_definitions(fit_bench PRIVATE
  GLINT_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  GLINT_CERES_VERSION="${Ceres_VERSION}")

# Runs the full core benchmark (about 30 s on 2 cores) and rewrites its section of
# docs/performance.md and docs/fit-accuracy-time.svg.
add_custom_target(bench-core
  COMMAND fit_bench
          --markdown "${PROJECT_SOURCE_DIR}/docs/performance.md"
          --svg "${PROJECT_SOURCE_DIR}/docs/fit-accuracy-time.svg"
          --command "${glint_bench_command}"
  DEPENDS fit_bench
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Core benchmark: fitting and the reference evaluator -> docs/performance.md")

if(GLINT_BUILD_TESTS)
  # One repetition of a few cells, written into the build tree: the harness and its document
  # writer keep working. No timing assertion.
  add_test(NAME fit_bench_smoke
           COMMAND fit_bench --quick
                   --markdown "${CMAKE_CURRENT_BINARY_DIR}/smoke/performance.md"
                   --svg "${CMAKE_CURRENT_BINARY_DIR}/smoke/fit-accuracy-time.svg")
  set_tests_properties(fit_bench_smoke PROPERTIES LABELS core)
endif()

# Copying a document (4 configurations of 1024 x 1024 layers) as the server does after every op,
# with Google Benchmark: copy-on-write layers (core/include/glint/core/layer.h). The "before"
# numbers come from the same file built against an older core (its header says how).
add_executable(layer_copy_bench layer_copy_bench.cpp)
target_link_libraries(layer_copy_bench PRIVATE glint_core benchmark::benchmark glint_warnings)
target_compile_definitions(layer_copy_bench PRIVATE GLINT_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
add_custom_target(bench-layer-copy
  COMMAND layer_copy_bench --markdown "${PROJECT_SOURCE_DIR}/docs/performance.md"
          --command "cmake --build ${glint_bench_build_dir} --target bench-layer-copy"
  DEPENDS layer_copy_bench
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Layer copy benchmark: copy-on-write documents -> docs/performance.md")
if(GLINT_BUILD_TESTS)
  add_test(NAME layer_copy_bench_smoke
           COMMAND layer_copy_bench --quick
                   --markdown "${CMAKE_CURRENT_BINARY_DIR}/smoke/layer-copy/performance.md")
  set_tests_properties(layer_copy_bench_smoke PROPERTIES LABELS core)
endif()

# Renderer: frame time per feature and LUT size, ratios to a Blinn-Phong baseline, end to end
# with WebP encoding. Runs on llvmpipe here, on the GPU where EGL finds one.
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE glint_renderer glint_core glint_warnings)
add_custom_target(bench-render
  COMMAND render_bench --reps 61 --runs 3 --markdown "${PROJECT_SOURCE_DIR}/docs/performance.md"
  DEPENDS render_bench
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Renderer benchmark -> docs/performance.md")

# Frame encoding: WebP, JPEG and PNG speed, size and PSNR (renderer/encode-bench.cmake).
include(${PROJECT_SOURCE_DIR}/renderer/encode-bench.cmake)

# Server: op to frame latency over the WebSocket, frame rate while the light is dragged, REST
# render throughput, against a `glint serve` the script starts itself (about 10 minutes on 2
# cores). Debian's interpreter: it sees python3-websockets.
add_custom_target(bench-server
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server_bench.py
          --glint $<TARGET_FILE:glint>
          --markdown ${PROJECT_SOURCE_DIR}/docs/performance.md
  DEPENDS glint
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Server benchmark: latency, frame rate, REST renders -> docs/performance.md")

if(GLINT_BUILD_TESTS)
  # A few ops, a short drag and a second of REST, written into the build tree: the harness
  # still drives the server and writes its section. No timing assertion.
  add_test(NAME server_bench_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server_bench.py
                   --glint $<TARGET_FILE:glint> --quick
                   --markdown ${CMAKE_CURRENT_BINARY_DIR}/smoke/performance.md)
  set_tests_properties(server_bench_smoke PROPERTIES LABELS server TIMEOUT 180)
  # Hostile clients (bench/hostile_bench.py, run by hand: its command is in docs/performance.md)
  # with small inputs, 2 s frame-rate windows and 50 idle connections, written into the build
  # tree: the harness gets to the end whatever the server does (a crash is counted, not a
  # failure) and writes its section. No timing or memory assertion.
  add_test(NAME hostile_bench_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile_bench.py
                   --glint $<TARGET_FILE:glint> --quick
                   --write ${CMAKE_CURRENT_BINARY_DIR}/smoke/hostile-performance.md)
  set_tests_properties(hostile_bench_smoke PROPERTIES LABELS server TIMEOUT 300)
  # Documents as actors (bench/actor_bench.py, run by hand: its command is in docs/performance.md)
  # with small counts (1,000 ops, 10 documents, 100 opened and closed, a 1000x1000 PNG), written
  # into the build tree: the harness drives every measure to its end and writes its section (a
  # measure the server refuses is a result; a bug of the harness exits 2 and fails the test). No
  # timing or memory assertion.
  add_test(NAME actor_bench_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/actor_bench.py
                   --binary $<TARGET_FILE:glint> --quick
                   --write ${CMAKE_CURRENT_BINARY_DIR}/smoke/actor-performance.md)
  set_tests_properties(actor_bench_smoke PROPERTIES LABELS server TIMEOUT 300)
endif()

# Browser: stroke-to-frame latency and the frame rate while the light is dragged, measured inside
# the studio's page (Debian's Chromium driven by playwright-core from tests/web/node_modules)
# against a `glint serve` the script starts itself, at 512x512 and 1280x1024 (about 4 minutes on
# 2 cores).
find_program(GLINT_NODE node)
if(GLINT_NODE)
  add_custom_target(bench-browser
    COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_bench.mjs
            --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
            --markdown ${PROJECT_SOURCE_DIR}/docs/performance.md
    DEPENDS glint
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    USES_TERMINAL
    COMMENT "Browser benchmark: stroke to frame, frames while the light is dragged -> docs/performance.md")
  if(GLINT_BUILD_TESTS AND EXISTS "${PROJECT_SOURCE_DIR}/tests/web/node_modules/playwright-core/package.json"
     AND EXISTS /usr/bin/chromium)
    # Five strokes of each kind and a 2 s drag per size, written into the build tree: the
    # harness still drives the studio and writes its section. No timing assertion.
    add_test(NAME browser_bench_smoke
             COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_bench.mjs
                     --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR} --quick
                     --markdown ${CMAKE_CURRENT_BINARY_DIR}/smoke/performance.md)
    set_tests_properties(browser_bench_smoke PROPERTIES LABELS web RUN_SERIAL TRUE TIMEOUT 300)
  endif()
endif()
