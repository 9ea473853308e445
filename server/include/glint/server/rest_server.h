// REST (cpp-httplib): documents, ops, history, stills, picking, uploads, exports and fitting
// (docs/protocol.md, "REST"), plus the studio's static files. httplib's header stays in
// rest_server.cpp.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "glint/core/result.h"

namespace glint::renderer {
class RenderThread;
}

namespace glint::server {

class Hub;
class ForegroundGate;
class Webhooks;

struct RestServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;          ///< 0: any free port
  std::string webDir;       ///< served at /; empty: no static files
  int wsPort = 8081;        ///< what /api/config tells browsers
  std::string publicWsUrl;  ///< overrides the WebSocket URL /api/config gives (behind a proxy)
  int threads = 32;         ///< workers; half-sent requests hold one each until the timeout
  int readTimeoutSeconds = 5;
  int writeTimeoutSeconds = 10;
  /// What background work (imports' decodes, stills' encodes) yields to: the frame service's
  /// rounds (task_runner.h). None: it never waits.
  const ForegroundGate* foreground = nullptr;
  /// The documents' webhooks (GET/POST/DELETE /api/docs/{id}/webhooks); none: those routes
  /// answer 503.
  Webhooks* webhooks = nullptr;
};

/// One route: its method, its path in OpenAPI form ("/api/docs/{id}") and the query parameters
/// it takes (any other is refused with 400).
struct RouteInfo {
  std::string method;  ///< "get", "post", "put", "delete"
  std::string path;
  std::vector<std::string> query;
};
/// Every route the REST server answers (tests compare it with openapi.json).
std::vector<RouteInfo> restRoutes();
/// The OpenAPI 3 description served at /api/openapi.json (server/openapi.json, embedded).
const std::string& openApiDocument();

class RestServer {
 public:
  static Result<std::unique_ptr<RestServer>> start(Hub& hub, renderer::RenderThread& render,
                                                   RestServerOptions options);
  ~RestServer();
  RestServer(const RestServer&) = delete;
  RestServer& operator=(const RestServer&) = delete;

  int port() const;
  void stop();

  struct Impl;

 private:
  explicit RestServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glint::server
