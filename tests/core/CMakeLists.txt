glint_add_gtest(core_tests core
  frame_test.cpp
  curve_test.cpp
  curve_table_test.cpp
  layer_test.cpp
  layer_description_test.cpp
  document_copy_test.cpp
  blend_test.cpp
  direction_test.cpp
  evaluator_test.cpp
  fit_test.cpp
  fit_robust_test.cpp
  ops_test.cpp
  validate_test.cpp
  examples_test.cpp
  layer_storage_test.cpp
  camera_test.cpp
)
target_link_libraries(core_tests PRIVATE glint_core)
# curve_table_test.cpp reads and writes tests/data/polar_curve_table.json.
target_compile_definitions(core_tests PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
