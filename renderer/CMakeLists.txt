# glint_renderer: headless EGL OpenGL, shader variants, meshes, frame encoding.
# Depends on core; GL, EGL, libwebp and OpenImageIO stay inside its .cpp files.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

# Meshes (tinyobjloader) and frame encoding (libwebp, OpenImageIO) describe their own sources.
include(${CMAKE_CURRENT_SOURCE_DIR}/mesh-sources.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/encode-sources.cmake)

# The GLSL files, embedded at build time; #line in each keeps compiler messages on the file's lines.
set(GLINT_SHADER_FILES mesh.vert plane.vert highlight.frag)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp)
list(TRANSFORM GLINT_SHADER_FILES PREPEND ${PROJECT_SOURCE_DIR}/shaders/ OUTPUT_VARIABLE shader_paths)
string(REPLACE ";" "," shader_list "${GLINT_SHADER_FILES}")  # a list would split the argument
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/shaders
          -DFILES=${shader_list} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${shader_paths} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding shaders/")

add_library(glint_renderer
  src/feature_set.cpp
  src/gpu_data.cpp
  src/program_source.cpp
  src/gl_context.cpp
  src/renderer.cpp
  src/render_thread.cpp
  src/turntable.cpp
  src/contact_sheet.cpp
  src/compare.cpp
  ${embedded}
  ${GLINT_RENDERER_MESH_SOURCES}
  ${GLINT_RENDERER_ENCODE_SOURCES}
)
add_library(glint::renderer ALIAS glint_renderer)
target_include_directories(glint_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${GLINT_RENDERER_MESH_INCLUDES})
target_link_libraries(glint_renderer PUBLIC glint_core
                      PRIVATE OpenGL::OpenGL OpenGL::EGL glint_warnings ${GLINT_RENDERER_ENCODE_LIBRARIES}
                              ${GLINT_RENDERER_MESH_LIBRARIES})
