# glint_core: the pure model. GLM for vectors, Ceres for the fit; no GL, sockets, JSON or files.
add_library(glint_core
  src/types.cpp
  src/frame.cpp
  src/polar_curve.cpp
  src/layer.cpp
  src/layer_description.cpp
  src/blend.cpp
  src/document.cpp
  src/evaluator.cpp
  src/fit.cpp
  src/paint.cpp
  src/ops.cpp
  src/validate.cpp
  src/layer_storage.cpp
  src/memory.cpp
  src/examples.cpp
)
add_library(glint::core ALIAS glint_core)
target_include_directories(glint_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glint_core PUBLIC glm::glm PRIVATE Ceres::ceres glint_warnings)
