// libFuzzer target: the REST server's request handlers, through the real server over a socket.
//
// Feeds: each input as raw HTTP bytes over a loopback TCP connection to a RestServer started as
// server/src/serve.cpp starts it (a Store in a fresh temporary folder, the examples seeded, a
// RenderThread on EGL/llvmpipe, a FrameService, a Hub; static files from the source tree's web/),
// listening on 127.0.0.1. Before each input a small two-configuration document "fuzz" is
// created with new tokens; after it every document the input made is removed and every example
// it changed is put back, so each input meets the same server state.
// The input's first byte picks how it is read:
//   - below 0xf0 ("structured"): byte 0 picks a route of restRoutes() sorted by path and method
//     (or, one past the last, the static files),
//     byte 1 the token (none, owner, edit, view, edit in ?token=, a wrong one), the document
//     (fuzz, the example fig7-trefoil, one that does not exist) and the Content-Type; the rest up
//     to the first '\n' is the route's further path segments ("0/color") and, after a '?', the
//     query string; what follows is the body. The target writes the request line and headers,
//     so the handlers behind the token checks see well-formed requests.
//   - 0xf0 and above ("raw"): the rest is sent as it is, after replacing {owner}, {edit} and
//     {view} by the current tokens (so raw requests can get past the token checks too).
// Checks: nothing crashes, leaks, hangs or trips ASan/UBSan in the server; the first response
// has an HTTP/1.x status line with a status between 100 and 599; a JSON body parses, and an
// error body (status 400 and above) is {"error": {"code", "message", "pointer"}} with strings;
// no handler throws (a 500 with code "internal" comes from the exception handler); a structured
// request always gets an answer.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_util.h"
#include "glint/core/document.h"
#include "glint/core/polar_curve.h"
#include "glint/protocol/codec.h"
#include "glint/renderer/mesh.h"
#include "glint/renderer/render_thread.h"
#include "glint/renderer/renderer.h"
#include "glint/server/frame_service.h"
#include "glint/server/rest_server.h"
#include "glint/server/session.h"
#include "glint/server/store.h"
#include "glint/server/tokens.h"

namespace fuzz = glint::fuzz;
namespace server = glint::server;
using nlohmann::json;

namespace {

constexpr const char* kFuzzDoc = "fuzz";
constexpr const char* kExampleDoc = "fig7-trefoil";

/// The running server and what the inputs may refer to.
struct World {
  std::filesystem::path dataDir;
  std::unique_ptr<server::Store> store;
  std::unique_ptr<glint::renderer::RenderThread> render;
  std::unique_ptr<server::RenderThreadQueue> renderQueue;
  std::unique_ptr<server::FrameService> frames;
  std::unique_ptr<server::Hub> hub;
  std::unique_ptr<server::RestServer> rest;
  std::string owner;
  std::vector<server::RouteInfo> routes;
  /// The examples as seeded: put back whenever an input changed one.
  std::map<std::string, glint::Document> examples;
  std::map<std::string, server::DocumentRecord> records;  ///< current id -> record
  glint::Document fuzzDocument;
};

World* world = nullptr;

/// serve.cpp's loadStoredMesh: "obj-N" is the OBJ file stored as image N.
glint::Result<glint::renderer::Mesh> loadStoredMesh(server::Store& store, const std::string& name) {
  const server::Limits limits;
  std::int64_t id = 0;
  const std::string_view digits = std::string_view(name).substr(name.rfind('-') + 1);
  if (!name.starts_with("obj-") ||
      std::from_chars(digits.data(), digits.data() + digits.size(), id).ec != std::errc())
    return glint::Problem{"", "unknown mesh '" + name + "'"};
  std::optional<server::StoredImage> file = store.image(id);
  if (!file || file->format != "obj") return glint::Problem{"", "no stored mesh '" + name + "'"};
  return glint::renderer::parseObj(
      std::string(file->bytes.begin(), file->bytes.end()), name,
      glint::renderer::ObjLimits{limits.maxObjTriangles, limits.maxObjVertices});
}

[[noreturn]] void setupFailed(const std::string& what, const std::vector<glint::Problem>& p) {
  fuzz::fail("fuzz_rest setup", what + ":\n" + fuzz::show(p));
}

void stopWorld() {
  if (!world) return;
  world->rest->stop();
  world->rest.reset();
  world->hub.reset();
  world->frames.reset();
  // The render thread is left running: destroying Mesa's llvmpipe context leaves 112 bytes that
  // its JIT code allocated unreachable (once per process, whatever was drawn), which LeakSanitizer
  // reports at exit with no frame to suppress them by. The process ends right after this.
  (void)world->render.release();
  world->store.reset();
  std::error_code ec;
  std::filesystem::remove_all(world->dataDir, ec);
  delete world;
  world = nullptr;
}

glint::Document smallDocument() {
  glint::Document d;
  d.name = "fuzz";
  d.highlight.layerSize = 16;
  d.highlight.angles = glint::uniformAngles(8);
  d.highlight.configs = {
      glint::makeConfiguration("normal", {0, 0, 1}, 8, 0.3, 16, {1, 1, 1}, 1.0),
      glint::makeConfiguration("tangent", {1, 0, 0}, 8, 0.2, 16, {1, 0.5, 0.25}, 0.8)};
  return d;
}

void startWorld() {
  signal(SIGPIPE, SIG_IGN);  // as serve.cpp: a peer that went away is an error code
  world = new World;
  const char* shm = "/dev/shm";
  const std::filesystem::path base =
      std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path();
  // A crash ends the process without atexit: folders of processes that are gone go first.
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(base, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("glint-fuzz-rest-", 0) != 0) continue;
    const std::string pid = name.substr(16, name.find('-', 16) - 16);
    if (!std::filesystem::exists("/proc/" + pid)) std::filesystem::remove_all(entry.path(), ec);
  }
  std::string pattern =
      (base / ("glint-fuzz-rest-" + std::to_string(getpid()) + "-XXXXXX")).string();
  if (!mkdtemp(pattern.data())) fuzz::fail("fuzz_rest setup", "mkdtemp failed");
  world->dataDir = pattern;

  auto store = server::Store::open(world->dataDir.string());
  if (!store) setupFailed("Store::open", store.problems());
  world->store = std::move(store.value());
  auto render = glint::renderer::RenderThread::start();
  if (!render) setupFailed("RenderThread::start", render.problems());
  world->render = std::move(render.value());
  world->renderQueue = std::make_unique<server::RenderThreadQueue>(*world->render);
  world->frames = std::make_unique<server::FrameService>(*world->renderQueue);
  world->owner = server::randomToken();
  world->hub = std::make_unique<server::Hub>(*world->store, world->frames.get(), server::Limits{},
                                             world->owner);
  // As serve.cpp: the renderer reads an uploaded mesh it does not hold from the store.
  world->render
      ->submit([store = world->store.get()](glint::renderer::Renderer& r) {
        r.setMeshSource([store](const std::string& name) { return loadStoredMesh(*store, name); });
      })
      .get();
  auto seeded = world->hub->seedExamples();
  if (!seeded) setupFailed("seedExamples", seeded.problems());
  for (const server::DocumentRecord& r : world->store->listDocuments()) {
    auto session = world->hub->open(r.id);
    if (!session) setupFailed("opening " + r.id, session.problems());
    world->examples[r.id] = *session.value()->snapshot();
  }
  world->fuzzDocument = smallDocument();

  server::RestServerOptions options;
  options.host = "127.0.0.1";
  options.port = 0;
  options.threads = 4;
  options.webDir = std::string(GLINT_SOURCE_DIR) + "/web";
  auto rest = server::RestServer::start(*world->hub, *world->render, options);
  if (!rest) setupFailed("RestServer::start", rest.problems());
  world->rest = std::move(rest.value());
  // Sorted by path, then method: tests/fuzz/make_seeds.py numbers server/openapi.json's routes
  // the same way (a server test checks that the two list the same routes).
  world->routes = server::restRoutes();
  std::sort(world->routes.begin(), world->routes.end(),
            [](const server::RouteInfo& a, const server::RouteInfo& b) {
              return a.path != b.path ? a.path < b.path : a.method < b.method;
            });
  std::atexit(stopWorld);
}

/// Creates the per-input document and reads every record (their tokens).
void prepareInput() {
  auto made = world->hub->create("fuzz", world->fuzzDocument, std::string(kFuzzDoc));
  if (!made) setupFailed("creating the fuzz document", made.problems());
  world->records.clear();
  for (const server::DocumentRecord& r : world->store->listDocuments()) world->records[r.id] = r;
}

/// Removes what the input made and restores what it changed.
void cleanUpAfterInput() {
  for (const server::DocumentRecord& r : world->store->listDocuments()) {
    const auto example = world->examples.find(r.id);
    if (example == world->examples.end()) {
      world->hub->remove(r.id);
    } else if (r.version != world->records[r.id].version || r.name != world->records[r.id].name) {
      world->hub->remove(r.id);
      world->hub->create(example->second.name, example->second, r.id);
    }
  }
  for (const auto& [id, doc] : world->examples)
    if (!world->store->findDocument(id)) world->hub->create(doc.name, doc, id);
}

std::string replaceAll(std::string text, std::string_view from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

/// Bytes that may not appear in a request target as they are (controls, space, '#', non-ASCII),
/// percent-encoded, so that a structured request stays well-formed.
std::string escapeTarget(std::string_view text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : text) {
    const auto b = static_cast<unsigned char>(c);
    if (b <= 0x20 || b >= 0x7f || c == '#') {
      out += '%';
      out += kHex[b >> 4];
      out += kHex[b & 15];
    } else {
      out += c;
    }
  }
  return out;
}

/// The structured request the first two bytes and the rest describe.
std::string structuredRequest(const std::uint8_t* data, std::size_t size, bool& needsAnswer) {
  needsAnswer = true;
  const std::size_t routeCount = world->routes.size() + 1;  // + the static files
  const std::size_t route = data[0] % routeCount;
  const std::uint8_t flags = size > 1 ? data[1] : 0;
  const std::string_view rest = size > 2 ? fuzz::asText(data + 2, size - 2) : std::string_view();
  const std::size_t newline = rest.find('\n');
  const std::string_view tail = rest.substr(0, newline);
  const std::string_view body =
      newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
  const std::size_t question = tail.find('?');
  std::string_view segments = tail.substr(0, question);
  const std::string_view query =
      question == std::string_view::npos ? std::string_view() : tail.substr(question + 1);

  const char* ids[4] = {kFuzzDoc, kFuzzDoc, kExampleDoc, "no-such-doc"};
  const std::string id = ids[(flags >> 3) & 3];
  const auto record = world->records.find(id);
  const std::string edit = record != world->records.end() ? record->second.editToken : "";
  const std::string view = record != world->records.end() ? record->second.viewToken : "";

  std::string method = "GET";
  std::string path;
  if (route == world->routes.size()) {
    path = "/" + escapeTarget(segments);
  } else {
    const server::RouteInfo& r = world->routes[route];
    method = r.method;
    for (char& c : method) c = static_cast<char>(c - 'a' + 'A');
    // "/api/docs/{id}/layers/{config}/{layer}": {id} is the document, the other parameters are
    // the tail's '/'-separated segments in order.
    std::string_view p = r.path;
    while (!p.empty()) {
      const std::size_t open = p.find('{');
      path += p.substr(0, open);
      if (open == std::string_view::npos) break;
      const std::size_t close = p.find('}', open);
      const std::string_view name = p.substr(open + 1, close - open - 1);
      if (name == "id") {
        path += id;
      } else {
        const std::size_t slash = segments.find('/');
        path += escapeTarget(segments.substr(0, slash));
        segments =
            slash == std::string_view::npos ? std::string_view() : segments.substr(slash + 1);
      }
      p.remove_prefix(close + 1);
    }
  }
  std::string target = path;
  std::string token;
  switch (flags & 7) {
    case 1:
    case 6:
      token = world->owner;
      break;
    case 2:
    case 7:
      token = edit;
      break;
    case 3:
      token = view;
      break;
    case 4:
      target += "?token=" + edit + (query.empty() ? "" : "&");
      break;
    case 5:
      token = std::string(32, 'A');
      break;
    default:
      break;
  }
  if (!query.empty())
    target += (target.find('?') == std::string::npos ? "?" : "") + escapeTarget(query);

  static const char* kTypes[4] = {"application/json", "application/octet-stream",
                                  "multipart/form-data; boundary=glint",
                                  "application/x-www-form-urlencoded"};
  std::string request = method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  if (!token.empty()) request += "Authorization: Bearer " + token + "\r\n";
  if (!body.empty() || method == "POST" || method == "PUT") {
    request += "Content-Type: " + std::string(kTypes[(flags >> 5) & 3]) + "\r\n";
    request += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  }
  request += "Connection: close\r\n\r\n";
  request += body;
  return request;
}

std::string rawRequest(const std::uint8_t* data, std::size_t size) {
  std::string text(fuzz::asText(data + 1, size - 1));
  const auto record = world->records.find(kFuzzDoc);
  text = replaceAll(std::move(text), "{owner}", world->owner);
  text = replaceAll(std::move(text), "{edit}", record->second.editToken);
  text = replaceAll(std::move(text), "{view}", record->second.viewToken);
  return text;
}

std::string lower(std::string_view s);

/// True once `response` holds a whole first response (headers, and the body its Content-Length
/// announces).
bool holdsWholeResponse(const std::string& response) {
  const std::size_t headersEnd = response.find("\r\n\r\n");
  if (headersEnd == std::string::npos) return false;
  const std::string headers = lower(std::string_view(response).substr(0, headersEnd));
  const std::size_t at = headers.find("\r\ncontent-length: ");
  if (at == std::string::npos) return true;
  return response.size() >= headersEnd + 4 + std::strtoull(headers.c_str() + at + 18, nullptr, 10);
}

/// Sends the request and reads until the server closes the connection. A structured request says
/// "Connection: close", so the server closes after answering. A raw one may leave the connection
/// open (keep-alive, or a request it has not finished): once the server has been quiet for a
/// while (50 ms after a whole response, 250 ms before any) the target half-closes, and the server
/// then closes. (Half-closing at once would be wrong: httplib writes no response on a socket
/// whose peer has half-closed, taking it for dead.)
std::string exchange(const std::string& request, bool raw) {
  using Clock = std::chrono::steady_clock;
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) fuzz::fail("socket", "socket() failed");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(world->rest->port()));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
    fuzz::fail("connect", "cannot connect to the REST server");
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  std::size_t sent = 0;
  std::string response;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  auto lastActivity = Clock::now();
  bool writing = !request.empty();
  bool halfClosed = false;
  for (;;) {
    const auto now = Clock::now();
    if (now >= deadline) {
      close(fd);
      fuzz::fail(
          "the server did not close the connection within 30 s",
          "request:\n" + request.substr(0, 2000) + "\n---- response:\n" + response.substr(0, 2000));
    }
    if (raw && !writing && !halfClosed) {
      const auto quiet = holdsWholeResponse(response) ? std::chrono::milliseconds(50)
                                                      : std::chrono::milliseconds(250);
      if (now - lastActivity >= quiet) {
        shutdown(fd, SHUT_WR);
        halfClosed = true;
      }
    }
    pollfd p{fd, static_cast<short>(POLLIN | (writing ? POLLOUT : 0)), 0};
    if (poll(&p, 1, 10) < 0) continue;
    if (writing && (p.revents & POLLOUT)) {
      const ssize_t n =
          send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        sent += static_cast<std::size_t>(n);
        lastActivity = Clock::now();
      }
      // A server that answers and closes before reading the whole body resets the rest.
      if ((n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) || sent == request.size())
        writing = false;
    }
    if (p.revents & (POLLIN | POLLHUP | POLLERR)) {
      char buffer[65536];
      const ssize_t n = recv(fd, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) break;  // closed, reset
      if (n > 0) {
        response.append(buffer, static_cast<std::size_t>(n));
        lastActivity = Clock::now();
      }
    }
  }
  close(fd);
  return response;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

/// Checks the first response of `response` (the request's first line decides about HEAD).
void checkResponse(const std::string& request, const std::string& response, bool needsAnswer) {
  const auto context = [&] {
    return "request:\n" + request.substr(0, 4000) + "\n---- response:\n" + response.substr(0, 4000);
  };
  if (response.empty()) {
    GLINT_FUZZ_CHECK(!needsAnswer, "no answer to a well-formed request\n" + context());
    return;
  }
  GLINT_FUZZ_CHECK(response.size() >= 12 && response.rfind("HTTP/1.", 0) == 0 &&
                       response[8] == ' ' && response[9] >= '1' && response[9] <= '5' &&
                       response[10] >= '0' && response[10] <= '9' && response[11] >= '0' &&
                       response[11] <= '9',
                   "not an HTTP status line\n" + context());
  const int status = std::stoi(response.substr(9, 3));
  const std::size_t headersEnd = response.find("\r\n\r\n");
  GLINT_FUZZ_CHECK(headersEnd != std::string::npos,
                   "the response's headers do not end\n" + context());
  const std::string headers = lower(std::string_view(response).substr(0, headersEnd));
  std::size_t length = std::string::npos;
  if (const std::size_t at = headers.find("\r\ncontent-length: "); at != std::string::npos)
    length = std::strtoull(headers.c_str() + at + 18, nullptr, 10);
  const bool isJson = headers.find("\r\ncontent-type: application/json") != std::string::npos;
  const bool head = request.rfind("HEAD ", 0) == 0;
  if (!isJson || head || length == std::string::npos) return;
  GLINT_FUZZ_CHECK(response.size() >= headersEnd + 4 + length,
                   "a JSON body cut short\n" + context());
  const std::string body = response.substr(headersEnd + 4, length);
  glint::Result<json> parsed = glint::protocol::parseJson(body);
  GLINT_FUZZ_CHECK(parsed.ok(), "a JSON body does not parse: " + parsed.error() + "\n" + context());
  if (status < 400) return;
  const json& j = parsed.value();
  GLINT_FUZZ_CHECK(j.is_object() && j.contains("error") && j["error"].is_object(),
                   "an error body without \"error\"\n" + context());
  const json& e = j["error"];
  for (const char* key : {"code", "message", "pointer"})
    GLINT_FUZZ_CHECK(e.contains(key) && e[key].is_string(),
                     std::string("an error without a string \"") + key + "\"\n" + context());
  GLINT_FUZZ_CHECK(!(status == 500 && e["code"] == "internal"),
                   "a handler threw (500 internal)\n" + context());
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startWorld();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  prepareInput();
  bool needsAnswer = false;
  const std::string request =
      data[0] >= 0xf0 ? rawRequest(data, size) : structuredRequest(data, size, needsAnswer);
  const std::string response = exchange(request, data[0] >= 0xf0);
  checkResponse(request, response, needsAnswer);
  cleanUpAfterInput();
  return 0;
}
