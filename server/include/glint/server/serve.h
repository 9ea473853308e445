// `glint serve`: wires the store, the render thread, the frame service, the hub, the WebSocket
// and REST servers together, seeds the examples on first start, prints where it listens, and
// runs until SIGINT or SIGTERM.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "glint/server/session.h"

namespace glint::server {

struct ServeOptions {
  std::string host = "127.0.0.1";
  int port = 8080;
  int wsPort = 8081;
  std::string dataDir = "./glint-data";
  std::string webDir;  ///< static files; empty: the source tree's web/ when it exists
  std::vector<std::string> origins;
  std::string publicWsUrl;
  Limits limits;
  /// A document with no client and no work leaves memory after this long.
  std::chrono::seconds evictAfter{60};
};

/// Runs the server; returns the process exit code (0 after a clean stop, 1 when it cannot start).
int runServer(const ServeOptions& options);

}  // namespace glint::server
