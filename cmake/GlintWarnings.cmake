# One warnings target, linked privately to Glint's own targets only (never to dependencies).
add_library(glint_warnings INTERFACE)
target_compile_options(glint_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference
  -Wimplicit-fallthrough)
