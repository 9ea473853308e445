# glint: the command-line program (fit, eval, check, example; later render and serve).
add_executable(glint
  main.cpp
  args.cpp
  commands.cpp
  render_command.cpp
  serve_command.cpp
)
target_link_libraries(glint PRIVATE glint_server glint_renderer glint_protocol glint_core nlohmann_json::nlohmann_json glint_warnings)
target_compile_definitions(glint PRIVATE GLINT_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
