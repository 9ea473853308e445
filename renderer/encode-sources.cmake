# Frame encoding and image files: libwebp (src/frame_encoder.cpp, src/animation.cpp), OpenImageIO and zlib
# (src/image_io.cpp). include() this from renderer/CMakeLists.txt before add_library(glint_renderer)
# and then:
#
#   add_library(glint_renderer ... ${GLINT_RENDERER_ENCODE_SOURCES})
#   target_link_libraries(glint_renderer PRIVATE ${GLINT_RENDERER_ENCODE_LIBRARIES})
#
# It defines:
#   GLINT_RENDERER_ENCODE_SOURCES    the sources (absolute paths)
#   GLINT_RENDERER_ENCODE_LIBRARIES  glint_oiio PkgConfig::libwebp PkgConfig::libwebpanim ZLIB::ZLIB
#   glint_oiio                       an INTERFACE target wrapping OpenImageIO::OpenImageIO
#   PkgConfig::libwebp               pkg-config's libwebp
#   PkgConfig::libwebpanim           pkg-config's libwebpmux and libwebpdemux (animated WebP)
#
# The public headers (image.h, frame_encoder.h) include none of these libraries, so they link
# PRIVATE. (A static glint_renderer still passes them to whatever links it; CMake resolves those
# names in this directory, so tests/ and bench/ need not see the imported targets.)
#
# OpenImageIO's exported target lists /usr/include/opencv4 in INTERFACE_INCLUDE_DIRECTORIES
# (Debian 12 builds it with OpenCV but does not depend on libopencv-core-dev), and CMake refuses
# to generate with a missing include directory. Absolute entries that do not exist are filtered
# out of OpenImageIO's imported targets here, which also covers a machine with OpenCV installed
# (then nothing is dropped).
#
# The encode benchmark (bench/encode_bench.cpp) is defined by renderer/encode-bench.cmake.

set(GLINT_RENDERER_ENCODE_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/frame_encoder.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/animation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/image_io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/image_resize.cpp
)
set(GLINT_RENDERER_ENCODE_LIBRARIES glint_oiio PkgConfig::libwebp PkgConfig::libwebpanim
    ZLIB::ZLIB)

# zlib: image_io.cpp checks PNG chunk CRCs before OpenImageIO reads a PNG.
if(NOT TARGET ZLIB::ZLIB)
  find_package(ZLIB REQUIRED)
endif()

if(NOT TARGET PkgConfig::libwebp)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(libwebp REQUIRED IMPORTED_TARGET libwebp)
endif()
# Animated WebP (src/animation.cpp): libwebpmux's encoder, libwebpdemux's decoder.
if(NOT TARGET PkgConfig::libwebpanim)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(libwebpanim REQUIRED IMPORTED_TARGET libwebpmux libwebpdemux)
endif()
# For encode-bench.cmake, which runs in bench/'s scope.
set(GLINT_LIBWEBP_VERSION "${libwebp_VERSION}" CACHE INTERNAL "libwebp version (pkg-config)")

if(NOT TARGET glint_oiio)
  find_package(OpenImageIO CONFIG REQUIRED)
  foreach(target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
    if(NOT TARGET ${target})
      continue()
    endif()
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs)
      continue()
    endif()
    set(kept "")
    foreach(dir IN LISTS dirs)
      if(IS_ABSOLUTE "${dir}" AND NOT dir MATCHES "\\$<" AND NOT EXISTS "${dir}")
        message(STATUS "glint: dropping missing include directory ${dir} from ${target}")
      else()
        list(APPEND kept "${dir}")
      endif()
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${kept}")
  endforeach()

  set(GLINT_OIIO_VERSION "${OpenImageIO_VERSION}" CACHE INTERNAL "OpenImageIO version")
  add_library(glint_oiio INTERFACE)
  target_link_libraries(glint_oiio INTERFACE OpenImageIO::OpenImageIO)
endif()
