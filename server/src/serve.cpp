#include "glint/server/serve.h"
#include "glint/server/task_runner.h"

#include <malloc.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "glint/renderer/mesh.h"
#include "glint/renderer/render_thread.h"
#include "glint/server/frame_service.h"
#include "glint/server/rest_server.h"
#include "glint/server/session.h"
#include "glint/server/store.h"
#include "glint/server/tokens.h"
#include "glint/server/ws_server.h"

namespace glint::server {

namespace {

/// The owner token lives in DATA/owner-token (mode 0600), created on first start.
Result<std::string> ownerToken(const std::string& dataDir) {
  const std::filesystem::path path = std::filesystem::path(dataDir) / "owner-token";
  if (std::ifstream in(path); in) {
    std::string token;
    std::getline(in, token);
    if (token.size() >= 32) return token;
    return Problem{"", path.string() + " holds no token; delete it to make a new one"};
  }
  const std::string token = randomToken();
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    if (!out) return Problem{"", "cannot write " + temporary.string()};
    ::chmod(temporary.c_str(), 0600);
    out << token << "\n";
    if (!out.flush()) return Problem{"", "cannot write " + temporary.string()};
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) return Problem{"", "cannot create " + path.string() + ": " + ec.message()};
  return token;
}

/// An uploaded mesh ("obj-N": the store's file N), read and parsed with the upload limits.
Result<renderer::Mesh> loadStoredMesh(Store& store, const std::string& name, const Limits& limits) {
  std::int64_t id = 0;
  const std::string_view digits = std::string_view(name).substr(name.rfind('-') + 1);
  if (!name.starts_with("obj-") ||
      std::from_chars(digits.data(), digits.data() + digits.size(), id).ec != std::errc())
    return Problem{"", "unknown mesh '" + name + "'"};
  std::optional<StoredImage> file = store.image(id);
  if (!file || file->format != "obj") return Problem{"", "no stored mesh '" + name + "'"};
  return renderer::parseObj(std::string(file->bytes.begin(), file->bytes.end()), name,
                            renderer::ObjLimits{limits.maxObjTriangles, limits.maxObjVertices});
}

int failed(const std::string& what, const std::vector<Problem>& problems) {
  std::cerr << "glint serve: " << what << ": "
            << (problems.empty() ? std::string("failed") : problems.front().toString()) << "\n";
  return 1;
}

}  // namespace

int runServer(const ServeOptions& options) {
  // Signals are taken by sigwait on this thread only: block them before any thread starts, so
  // every thread inherits the mask.
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGINT);
  sigaddset(&stopSignals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);
  signal(SIGPIPE, SIG_IGN);  // a peer that went away is an error code, not a dead server
  // As many malloc arenas as cores (glibc's default is 8 per core): every httplib worker that
  // took a large body kept it in an arena of its own, and six 24 MB uploads left 190 MB that
  // malloc_trim could not return; with one arena per core it returns all of it.
  mallopt(M_ARENA_MAX, static_cast<int>(std::max(2u, std::thread::hardware_concurrency())));

  // Frames first: background work (imports, the actors' heavy lane, stills' encodes, the
  // store's checkpoints) yields to the frame service's rounds of draws and encodes
  // (task_runner.h).
  auto foreground = std::make_unique<ForegroundGate>();
  StoreOptions storeOptions;
  storeOptions.beforeCheckpoint = ForegroundGate::yielder(foreground.get());
  Result<std::unique_ptr<Store>> store = Store::open(options.dataDir, storeOptions);
  if (!store) return failed("storage", store.problems());
  Result<std::string> owner = ownerToken(options.dataDir);
  if (!owner) return failed("owner token", owner.problems());
  Result<std::unique_ptr<renderer::RenderThread>> render = renderer::RenderThread::start();
  if (!render) return failed("renderer", render.problems());
  const renderer::GlInfo info =
      render.value()->submit([](renderer::Renderer& r) { return r.info(); }).get();
  auto renderQueue = std::make_unique<RenderThreadQueue>(*render.value());
  auto frames = std::make_unique<FrameService>(
      *renderQueue, FrameOptions{}, FrameService::Threading::OwnThread, foreground.get());
  // Document actors run on one thread per core (their heavy commands on as many in the
  // background: session.h, "Lanes"), loads on their own threads (mostly waiting for the disk), so
  // that none ever runs on a thread that serves sockets.
  const int cores = static_cast<int>(std::max(2u, std::thread::hardware_concurrency()));
  auto actors = std::make_unique<ComputePool>(cores, "actor");
  auto heavyActors = std::make_unique<ComputePool>(cores, "actor-heavy", ThreadPriority::Background,
                                                   foreground.get());
  auto loaders = std::make_unique<ComputePool>(4, "loader");
  auto hub = std::make_unique<Hub>(*store.value(), frames.get(), options.limits, owner.value(),
                                   actors.get(), loaders.get(), heavyActors.get());
  // Uploaded meshes (OBJ files in the store) are known by name at once, but read, parsed and sent
  // to the GPU only when a draw first needs one: a start costs nothing per stored mesh.
  for (const std::int64_t id : store.value()->imageIdsOfFormat("obj"))
    hub->registerMesh("obj-" + std::to_string(id));
  render.value()
      ->submit([store = store.value().get(), limits = options.limits](renderer::Renderer& r) {
        r.setMeshSource([store, limits](const std::string& name) -> Result<renderer::Mesh> {
          return loadStoredMesh(*store, name, limits);
        });
      })
      .get();
  Result<int> seeded = hub->seedExamples();
  if (!seeded) return failed("seeding the examples", seeded.problems());

  const std::string restOrigin = "http://" + options.host + ":" + std::to_string(options.port);
  WsServerOptions wsOptions;
  wsOptions.host = options.host;
  wsOptions.port = options.wsPort;
  wsOptions.allowedOrigins = options.origins;
  for (const std::string& host : {options.host, std::string("localhost"), std::string("127.0.0.1")})
    wsOptions.allowedOrigins.push_back("http://" + host + ":" + std::to_string(options.port));
  Result<std::unique_ptr<WsServer>> ws = WsServer::start(*hub, *frames, wsOptions);
  if (!ws) return failed("WebSocket", ws.problems());

  RestServerOptions restOptions;
  restOptions.host = options.host;
  restOptions.port = options.port;
  restOptions.wsPort = ws.value()->port();
  restOptions.publicWsUrl = options.publicWsUrl;
  restOptions.webDir = options.webDir;
  restOptions.foreground = foreground.get();
  Result<std::unique_ptr<RestServer>> rest = RestServer::start(*hub, *render.value(), restOptions);
  if (!rest) return failed("REST", rest.problems());

  const std::string url = "http://" + options.host + ":" + std::to_string(rest.value()->port());
  std::cout << "glint serve: " << url << "/ (WebSocket ws://" << options.host << ":"
            << ws.value()->port() << "/ws)\n"
            << "glint serve: renderer " << info.renderer << " (" << info.vendor << ")\n"
            << "glint serve: data in " << store.value()->location() << "; "
            << (seeded.value() > 0 ? std::to_string(seeded.value()) + " examples created"
                                   : std::string("documents restored"))
            << "\n"
            << "studio: " << url << "/#owner=" << owner.value() << "\n"
            << std::flush;

  // While it waits for a stop signal, this thread gives the heap's free pages back to the
  // system every few seconds: glibc keeps what a burst of large requests freed (a 30 MB body,
  // a refused document) mapped otherwise, and retained memory would only grow.
  int signal = 0;
  for (;;) {
    const timespec every{5, 0};
    signal = sigtimedwait(&stopSignals, nullptr, &every);
    if (signal == SIGINT || signal == SIGTERM) break;
    hub->evictIdle(options.evictAfter);
    malloc_trim(0);
  }
  std::cout << "glint serve: stopping (" << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ")\n"
            << std::flush;
  rest.value()->stop();
  ws.value()->stop();
  // Sessions hold the connections' sinks; they go before the WebSocket server that owns the
  // connections' I/O, then the frame service, then the render thread.
  // Actors finish their queued commands (each pool runs what is queued when it stops), then the
  // hub goes. An actor that moves to the other lane's pool after that one stopped is dropped
  // there with its unanswered commands (no client is connected to hear them).
  actors->stop();
  heavyActors->stop();
  loaders->stop();
  hub.reset();
  ws.value().reset();
  frames.reset();
  return 0;
}

}  // namespace glint::server
