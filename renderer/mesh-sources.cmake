# The renderer's GL-free mesh half (include/glint/renderer/mesh.h): procedural meshes and OBJ
# import. Include this from renderer/CMakeLists.txt, then add the three lists to glint_renderer:
#
#   include(${CMAKE_CURRENT_SOURCE_DIR}/mesh-sources.cmake)
#   target_sources(glint_renderer PRIVATE ${GLINT_RENDERER_MESH_SOURCES})
#   target_include_directories(glint_renderer PRIVATE ${GLINT_RENDERER_MESH_INCLUDES})
#   target_link_libraries(glint_renderer PRIVATE ${GLINT_RENDERER_MESH_LIBRARIES})
#
# The public header needs only glint_core (Result, GLM), which glint_renderer links anyway.
#
# tinyobjloader: Debian 12's libtinyobjloader-dev is not header-only. It ships
# /usr/include/tiny_obj_loader.h, a compiled libtinyobjloader.so (float real_t) and a CMake
# config with the imported target tinyobjloader::tinyobjloader (and tinyobjloader_double, which
# adds TINYOBJLOADER_USE_DOUBLE; not used here). So obj_loader.cpp includes the header without
# TINYOBJLOADER_IMPLEMENTATION and links the library. The include directory is /usr/include,
# which the target also carries; GLINT_RENDERER_MESH_INCLUDES is kept for the include() contract.
find_package(tinyobjloader CONFIG REQUIRED)

set(GLINT_RENDERER_MESH_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/mesh.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/obj_loader.cpp
)
set(GLINT_RENDERER_MESH_INCLUDES ${TINYOBJLOADER_INCLUDE_DIRS})
set(GLINT_RENDERER_MESH_LIBRARIES tinyobjloader::tinyobjloader)
