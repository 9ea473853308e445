# One warnings target, linked privately to Glint's own targets only (never to dependencies).
add_library(glint_warnings INTERFACE)
target_compile_options(glint_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference
  -Wimplicit-fallthrough)
# GCC 12 reports -Wrestrict inside libstdc++'s std::string concatenation at -O2 and above, a known
# false positive (GCC bug 105329, fixed in 13); it fired in three of our files.
target_compile_options(glint_warnings INTERFACE
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)
