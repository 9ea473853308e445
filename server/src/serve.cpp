#include "glint/server/serve.h"
#include "glint/server/task_runner.h"

#include <malloc.h>
#include <signal.h>
#include <sys/stat.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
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
#include "glint/server/webhooks.h"
#include "glint/server/ws_server.h"
#include "unexpected.h"

namespace glint::server {

namespace {

/// DATA/owner-token (mode 0600): the owner token of one node, and a copy of a cluster's.
std::filesystem::path ownerTokenPath(const std::string& dataDir) {
  return std::filesystem::path(dataDir) / "owner-token";
}

/// The token in DATA/owner-token, nullopt when there is no file; a problem when it holds none.
Result<std::optional<std::string>> readOwnerToken(const std::string& dataDir) {
  const std::filesystem::path path = ownerTokenPath(dataDir);
  std::ifstream in(path);
  if (!in) return std::optional<std::string>();
  std::string token;
  std::getline(in, token);
  if (token.size() >= 32) return std::optional<std::string>(token);
  return Problem{"", path.string() + " holds no token; delete it to make a new one"};
}

Result<bool> writeOwnerToken(const std::string& dataDir, const std::string& token) {
  std::error_code ec;
  std::filesystem::create_directories(dataDir, ec);
  const std::filesystem::path path = ownerTokenPath(dataDir);
  // Its own temporary file: the nodes of a cluster on one folder write the same token at once.
  const std::filesystem::path temporary = path.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::trunc);
    if (!out) return Problem{"", "cannot write " + temporary.string()};
    ::chmod(temporary.c_str(), 0600);
    out << token << "\n";
    if (!out.flush()) return Problem{"", "cannot write " + temporary.string()};
  }
  std::filesystem::rename(temporary, path, ec);
  if (ec) return Problem{"", "cannot create " + path.string() + ": " + ec.message()};
  return true;
}

/// One node's owner token: DATA/owner-token, created on first start. A cluster's nodes share
/// one, kept in the database: the first node to start writes its file's token there (or a new
/// one), and every node keeps a copy in its data folder. A node whose file holds another token
/// refuses to start rather than answer to two owners.
Result<std::string> ownerToken(const std::string& dataDir, Store* cluster) {
  Result<std::optional<std::string>> file = readOwnerToken(dataDir);
  if (!file) return file.problems();
  if (!cluster) {
    if (file.value()) return *file.value();
  } else {
    Result<std::string> shared =
        cluster->setting("owner-token", file.value().value_or(randomToken()));
    if (!shared) return shared.problems();
    if (file.value() && *file.value() != shared.value())
      return Problem{"", ownerTokenPath(dataDir).string() +
                             " is not this cluster's owner token (the database keeps it): remove "
                             "the file, or put the cluster's token in it"};
    if (file.value()) return shared.value();
    file.value() = shared.value();
  }
  const std::string token = file.value().value_or(randomToken());
  if (Result<bool> written = writeOwnerToken(dataDir, token); !written) return written.problems();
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

std::string hostName() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0 || !name[0]) return "node";
  return name;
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
  const std::string location = options.store.empty() ? options.dataDir : options.store;
  const bool cluster = Store::isDatabaseUrl(location);
  Result<std::unique_ptr<Store>> store = Store::open(location, storeOptions);
  if (!store) return failed("storage", store.problems());
  Result<std::string> owner = ownerToken(options.dataDir, cluster ? store.value().get() : nullptr);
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
  // In a cluster a load may wait up to a lease for a dead owner's lease to run out (Hub::claim):
  // enough loaders that the documents of a dead node, asked for at once, wait side by side.
  auto loaders = std::make_unique<ComputePool>(cluster ? 32 : 4, "loader");
  // Pipelines' hooks hear the documents' events beside the frame service (webhooks.h).
  auto webhooks = std::make_unique<Webhooks>(*store.value());
  auto listeners = std::make_unique<DocumentListeners>(
      std::vector<DocumentListener*>{frames.get(), webhooks.get()});
  auto hub = std::make_unique<Hub>(*store.value(), listeners.get(), options.limits, owner.value(),
                                   actors.get(), loaders.get(), heavyActors.get());
  const std::string nodeId = options.nodeId.empty() ? hostName() : options.nodeId;
  if (cluster) {
    Ownership ownership;
    // The incarnation: a restarted node is another holder, fenced from its former self.
    ownership.holder = nodeId + "/" + randomToken().substr(0, 8);
    ownership.restUrl = options.advertiseUrl.empty()
                            ? "http://" + options.host + ":" + std::to_string(options.port)
                            : options.advertiseUrl;
    ownership.wsUrl = !options.advertiseWsUrl.empty() ? options.advertiseWsUrl
                      : !options.advertiseUrl.empty()
                          ? "ws" + options.advertiseUrl.substr(4)  // http → ws, https → wss
                          : "ws://" + options.host + ":" + std::to_string(options.wsPort);
    ownership.lease = options.lease;
    hub->shareStore(ownership);
  }
  // Uploaded meshes (OBJ files in the store) are known by name at once, but read, parsed and sent
  // to the GPU only when a draw first needs one: a start costs nothing per stored mesh.
  for (const StoredImage& mesh : store.value()->imagesOfFormat("obj"))
    hub->registerMesh("obj-" + std::to_string(mesh.id), mesh.docId);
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
  restOptions.webhooks = webhooks.get();
  Result<std::unique_ptr<RestServer>> rest = RestServer::start(*hub, *render.value(), restOptions);
  if (!rest) return failed("REST", rest.problems());

  // The leases of the documents this node holds are renewed every third of a lease; a renewal
  // that finds one taken over lets that document go (its clients reconnect to the new owner).
  std::atomic<bool> stopping{false};
  std::thread leaseKeeper;
  if (cluster)
    leaseKeeper = std::thread([&] {
      while (!stopping) {
        try {
          hub->renewLeases();
        } catch (...) {
          logUnexpected("the lease keeper");
        }
        for (auto until = std::chrono::steady_clock::now() + options.lease / 3;
             !stopping && std::chrono::steady_clock::now() < until;)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });

  const std::string url = "http://" + options.host + ":" + std::to_string(rest.value()->port());
  std::cout << "glint serve: " << url << "/ (WebSocket ws://" << options.host << ":"
            << ws.value()->port() << "/ws)\n"
            << "glint serve: renderer " << info.renderer << " (" << info.vendor << ")\n"
            << (cluster ? "glint serve: node " + nodeId + " of a cluster, lease " +
                              std::to_string(options.lease.count()) + " ms\n"
                        : std::string())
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
  // Every commit is done: the next owners may take the documents at once.
  stopping = true;
  if (leaseKeeper.joinable()) leaseKeeper.join();
  hub->releaseLeases();
  hub.reset();
  ws.value().reset();
  frames.reset();
  return 0;
}

}  // namespace glint::server
