# glint_server: sessions, storage, frames, REST and WebSocket (docs/architecture.md).
# Depends on protocol and renderer. Each heavy library stays in its own translation unit:
# SQLite in store_sqlite.cpp, libpq in store_postgres.cpp, zstd and zlib in blob_codec.cpp, Boost.Beast in ws_server.cpp (and the
# private ws_connection.h it shares with its test), cpp-httplib in rest_server.cpp and (its client)
# webhooks.cpp.
find_package(SQLite3 REQUIRED)
# libpq: the PostgreSQL store of a cluster (store_postgres.cpp).
find_package(PostgreSQL REQUIRED)
find_package(Boost REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
# libcrypto: SHA-256 of author keys (tokens.cpp) and of stored blobs (the store).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# The store's blob compression (blob_codec.cpp; docs/storage.md measured zstd against zlib).
find_package(zstd CONFIG REQUIRED)
find_package(ZLIB REQUIRED)

add_library(glint_server
  src/tokens.cpp
  src/footprint.cpp
  src/store_common.cpp
  src/store_sqlite.cpp
  src/store_postgres.cpp
  src/blob_codec.cpp
  src/blob_text.cpp
  src/document_load.cpp
  src/session.cpp
  src/frame_service.cpp
  src/ws_server.cpp
  src/rest_server.cpp
  src/exports.cpp
  src/webhooks.cpp
  src/serve.cpp
  src/unexpected.cpp
  src/task_runner.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp
)
add_library(glint::server ALIAS glint_server)
target_include_directories(glint_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(glint_server
  PUBLIC glint_protocol glint_renderer glint_core nlohmann_json::nlohmann_json
  PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL OpenSSL::Crypto zstd::libzstd_shared ZLIB::ZLIB Boost::headers PkgConfig::HTTPLIB Threads::Threads glint_warnings)

# The OpenAPI description is a hand-written file (a test compares it with the routes that exist),
# embedded at configure time.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json GLINT_OPENAPI_JSON)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/openapi.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp @ONLY)
# Boost.Asio's scheduler trips GCC 12's -Wnull-dereference in code that is not ours.
set_source_files_properties(src/ws_server.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
