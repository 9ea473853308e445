// The WebSocket endpoint (Boost.Beast), at path /ws: decodes client messages at the edge and
// hands typed values to the Hub's sessions and the FrameService (docs/protocol.md, "WebSocket").
// Beast's headers stay in ws_server.cpp.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "glint/core/result.h"

namespace glint::server {

class Hub;
class FrameService;

struct WsServerOptions {
  std::string host = "127.0.0.1";
  int port = 8081;  ///< 0: any free port (see WsServer::port)
  /// Origins a browser may connect from ("http://host:port"); a handshake without Origin is
  /// allowed (not a browser), one with another Origin gets 403.
  std::vector<std::string> allowedOrigins;
  int threads = 2;
  /// Connections past hello, all documents together; more get HTTP 503 at the upgrade.
  int maxConnections = 512;
  /// Connections not past hello yet (docs/protocol.md, "Limits"): a newcomer past either bound
  /// evicts the oldest waiting one (of its address, or of all).
  int maxWaitingForHello = 256;
  int maxWaitingPerAddress = 64;
  /// Text queued for all clients together; past it, the clients holding the most are closed as
  /// too slow (4008).
  std::size_t maxQueuedBytes = 256u << 20;
};

class WsServer {
 public:
  static Result<std::unique_ptr<WsServer>> start(Hub& hub, FrameService& frames,
                                                 WsServerOptions options);
  ~WsServer();
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  int port() const;
  void stop();

  struct Impl;

 private:
  explicit WsServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glint::server
