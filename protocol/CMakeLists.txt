# glint_protocol: JSON <-> typed documents and ops, versioned; the one place JSON meets the model.
add_library(glint_protocol
  src/base64.cpp
  src/json_parse.cpp
  src/json_reader.cpp
  src/json_writer.cpp
  src/schema.cpp
  src/codec.cpp
  src/json_schema.cpp
  src/document_file.cpp
  src/messages.cpp
  src/server_messages.cpp
)
add_library(glint::protocol ALIAS glint_protocol)
target_include_directories(glint_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glint_protocol PUBLIC glint_core nlohmann_json::nlohmann_json PRIVATE glint_warnings)
