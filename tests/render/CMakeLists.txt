# Renderer tests (label render). They need no GPU: Mesa's llvmpipe renders on the CPU over EGL.
glint_add_gtest(render_tests render render_test.cpp render_thread_test.cpp feature_set_test.cpp
                review_renders_test.cpp curve_table_render_test.cpp)
target_link_libraries(render_tests PRIVATE glint_renderer glint_core)
# curve_table_render_test.cpp reads tests/data/polar_curve_table.json.
target_compile_definitions(render_tests PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mesh_test.cpp)
  glint_add_gtest(mesh_tests render mesh_test.cpp)
  target_link_libraries(mesh_tests PRIVATE glint_renderer glint_core)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/encode_test.cpp)
  glint_add_gtest(encode_tests render encode_test.cpp)
  target_link_libraries(encode_tests PRIVATE glint_renderer glint_core)
endif()

# Golden images of the paper's scenes through `glint render`, compared with idiff. Failures
# leave actual and difference images in the build tree (golden-out/).
find_program(GLINT_PYTHON NAMES python3 REQUIRED)
add_test(NAME golden_images
  COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/golden_test.py --glint $<TARGET_FILE:glint>
          --out ${CMAKE_CURRENT_BINARY_DIR}/golden-out)
set_tests_properties(golden_images PROPERTIES LABELS render TIMEOUT 300)
# The one way goldens change: after looking at a failure's diff, approve the new pictures.
add_custom_target(approve-goldens
  COMMAND ${GLINT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/golden_test.py --glint $<TARGET_FILE:glint>
          --approve
  DEPENDS glint
  COMMENT "Re-rendering tests/render/golden/*.png")
