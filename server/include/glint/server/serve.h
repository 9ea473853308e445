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
  /// Where documents live: "" (the data folder's SQLite database) or a postgresql:// URL, which
  /// makes this server a node of a cluster that shares the database (docs/deploy.md).
  std::string store;
  /// A cluster node's name in the leases ("": the host name).
  std::string nodeId;
  /// Where clients reach this node, through the proxy ("": http://HOST:PORT); the WebSocket's
  /// base ("": the same with ws://, or ws://HOST:WS-PORT without an advertised URL).
  std::string advertiseUrl;
  std::string advertiseWsUrl;
  /// A document's lease in a cluster.
  std::chrono::milliseconds lease{3000};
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
