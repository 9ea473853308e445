glint_add_gtest(protocol_tests core
  base64_test.cpp
  parse_test.cpp
  codec_test.cpp
  roundtrip_test.cpp
  docs_examples_test.cpp
  document_file_test.cpp
  client_messages_test.cpp
  server_messages_test.cpp
  limits_test.cpp
)
target_link_libraries(protocol_tests PRIVATE glint_protocol)
# docs_examples_test reads docs/protocol.md from the source tree.
target_compile_definitions(protocol_tests PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
