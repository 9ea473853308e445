# Renderer tests (label render). They need no GPU: Mesa's llvmpipe renders on the CPU over EGL.
glint_add_gtest(render_tests render render_test.cpp feature_set_test.cpp)
target_link_libraries(render_tests PRIVATE glint_renderer glint_core)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mesh_test.cpp)
  glint_add_gtest(mesh_tests render mesh_test.cpp)
  target_link_libraries(mesh_tests PRIVATE glint_renderer glint_core)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/encode_test.cpp)
  glint_add_gtest(encode_tests render encode_test.cpp)
  target_link_libraries(encode_tests PRIVATE glint_renderer glint_core)
endif()
