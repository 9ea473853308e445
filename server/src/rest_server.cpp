// REST on cpp-httplib 0.11.4 (Debian's). Hardening that library lacks is done here, before a
// body is read (docs/deploy.md says what remains for the reverse proxy):
//   - a pre-routing check refuses Transfer-Encoding (chunked bodies slip past
//     payload_max_length), more than one Content-Length, a Content-Length over its route's limit,
//     and more headers than kMaxHeaderCount / kMaxHeaderBytes;
//   - one request per connection, so that a refused body is never read;
//   - TCP_NODELAY (a GET took 43.5 ms without it, 1.5 ms with it), read and write timeouts, and
//     enough workers that a few half-sent requests cannot hold them all.
// Live data never streams over HTTP (a stream holds a worker); frames go over the WebSocket.
#include "glint/server/rest_server.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <regex>
#include <semaphore>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/core/fit.h"
#include "glint/core/polar_curve.h"
#include "glint/core/validate.h"
#include "glint/protocol/base64.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/limits.h"
#include "glint/protocol/messages.h"
#include "glint/protocol/server_messages.h"
#include "glint/renderer/animation.h"
#include "glint/renderer/compare.h"
#include "glint/renderer/contact_sheet.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/image.h"
#include "glint/renderer/mesh.h"
#include "glint/renderer/render_thread.h"
#include "glint/renderer/turntable.h"
#include "glint/server/exports.h"
#include "glint/server/frame_service.h"
#include "glint/server/session.h"
#include "glint/server/task_runner.h"
#include "glint/server/tokens.h"
#include "glint/server/webhooks.h"
#include "render_cache.h"
#include "render_jobs.h"
#include "unexpected.h"

namespace glint::server {

namespace {

using httplib::Request;
using httplib::Response;
using nlohmann::json;

// ---- answers ----------------------------------------------------------------------------------

void sendJson(Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(protocol::dumpJson(body), "application/json");
}

void sendError(Response& res, int status, const std::string& code, const std::string& message,
               const std::string& pointer = "") {
  sendJson(res, status, {{"error", {{"code", code}, {"message", message}, {"pointer", pointer}}}});
}

void sendProblems(Response& res, int status, const std::string& code,
                  const std::vector<Problem>& problems) {
  const Problem p = problems.empty() ? Problem{"", code} : problems.front();
  json body = {{"error", {{"code", code}, {"message", p.message}, {"pointer", p.pointer}}}};
  if (problems.size() > 1) {
    json all = json::array();
    for (const Problem& q : problems)
      all.push_back({{"pointer", q.pointer}, {"message", q.message}});
    body["error"]["problems"] = std::move(all);
  }
  sendJson(res, status, body);
}

/// The status for an op outcome's code.
int statusFor(const std::string& code) {
  if (code == "read-only" || code == "forbidden") return 403;
  if (code == "conflict" || code == kNameTaken) return 409;
  if (code == kNotFound) return 404;
  if (code == kPreconditionFailed) return 412;
  if (code == kMoved) return 503;  // the document left this node while the write waited
  if (code == "storage") return 500;
  if (code == "too-large") return 413;
  return 400;
}

// ---- versions as entity tags (RFC 9110 section 8.8.3, 13.1.1) ----------------------------------

/// Every answer that is a document, or that changed one, carries its version as a strong ETag.
void setVersionTag(Response& res, std::uint64_t version) {
  res.set_header("ETag", "\"" + std::to_string(version) + "\"");
}

/// The request's If-Match as a precondition on the document's version: absent or `*` holds for
/// any version; otherwise a list of entity tags of which one must be the version, compared
/// strongly (a weak tag, W/"7", never matches). Writes 400 and returns nullopt when the header is
/// not a list of entity tags.
std::optional<VersionPrecondition> ifMatchOf(const Request& req, Response& res) {
  VersionPrecondition out;
  if (!req.has_header("If-Match")) return out;
  const std::string value = req.get_header_value("If-Match");
  auto bad = [&] {
    sendError(res, 400, "bad-request",
              "If-Match must be * or a list of quoted versions, such as \"12\" (the ETag of the "
              "document's last answer)");
    return std::nullopt;
  };
  std::size_t i = 0;
  auto skipSpace = [&] {
    while (i < value.size() && (value[i] == ' ' || value[i] == '\t')) ++i;
  };
  skipSpace();
  if (value.compare(i, 1, "*") == 0) {
    ++i;
    skipSpace();
    return i == value.size() ? std::optional<VersionPrecondition>(out) : bad();
  }
  out.anyOf.emplace();
  while (true) {
    skipSpace();
    const bool weak = value.compare(i, 2, "W/") == 0;
    if (weak) i += 2;
    if (i >= value.size() || value[i] != '"') return bad();
    const std::size_t close = value.find('"', i + 1);
    if (close == std::string::npos) return bad();
    const std::string tag = value.substr(i + 1, close - i - 1);
    i = close + 1;
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(tag.data(), tag.data() + tag.size(), v);
    if (!weak && ec == std::errc() && end == tag.data() + tag.size()) out.anyOf->push_back(v);
    skipSpace();
    if (i == value.size()) return out;
    if (value[i] != ',') return bad();
    ++i;
  }
}

/// 412 with the version the document is at now (its ETag).
void sendStale(Response& res, std::uint64_t current, const std::vector<Problem>& problems) {
  setVersionTag(res, current);
  sendProblems(res, 412, kPreconditionFailed, problems);
}

/// A refused write: 412 (with the current ETag) when its If-Match was stale, else the code's
/// status.
void sendRefusal(Response& res, const Session& session, const std::string& code,
                 const std::vector<Problem>& problems) {
  if (code == kPreconditionFailed) return sendStale(res, session.snapshot()->version, problems);
  if (code == kMoved) res.set_header("Retry-After", "1");
  sendProblems(res, statusFor(code), code, problems);
}

/// The check of If-Match before a write's expensive part (an upload's decode); the write checks
/// it again on the actor, where nothing can come between.
bool preconditionHoldsNow(const Session& session, const VersionPrecondition& precondition,
                          Response& res) {
  const std::uint64_t now = session.snapshot()->version;
  if (precondition.holds(now)) return true;
  sendStale(res, now, precondition.problemsAt(now));
  return false;
}

// ---- requests -----------------------------------------------------------------------------------

/// The request's token: `Authorization: Bearer TOKEN` (the scheme's name in any case, RFC 7235
/// section 2.1, with one or more spaces before the token), else `?token=`.
std::string tokenOf(const Request& req) {
  const std::string auth = req.get_header_value("Authorization");
  constexpr std::string_view kScheme = "bearer";
  if (auth.size() > kScheme.size() && auth[kScheme.size()] == ' ' &&
      std::equal(kScheme.begin(), kScheme.end(), auth.begin(),
                 [](char a, char b) { return a == std::tolower(static_cast<unsigned char>(b)); })) {
    const std::size_t start = auth.find_first_not_of(' ', kScheme.size());
    return start == std::string::npos ? std::string() : auth.substr(start);
  }
  return req.get_param_value("token");
}

/// Who a REST write is by: the token's public id (every script with one token is one author,
/// and nobody can write as another token), shown with the body's `author` name or "rest".
Author restAuthor(const Request& req, const std::string& name) {
  return Author{publicIdOf(tokenOf(req), "t-"), name.empty() ? "rest" : name};
}

std::optional<json> bodyJson(const Request& req, Response& res, const Limits& limits) {
  if (req.body.empty()) {
    sendError(res, 400, "bad-json", "the request needs a JSON body");
    return std::nullopt;
  }
  json partial;
  Result<json> parsed = protocol::parseJson(req.body, limits.maxJsonValues, &partial);
  if (!parsed) {
    if (partial.is_null())
      sendProblems(res, 400, "bad-json", parsed.problems());
    else
      sendProblems(res, 413, "too-large", parsed.problems());
    return std::nullopt;
  }
  if (!parsed->is_object()) {
    sendError(res, 400, "bad-message", "must be a JSON object");
    return std::nullopt;
  }
  return std::move(parsed.value());
}

/// The layer budget (checkDocumentBudget) read off a document's JSON, before decoding allocates
/// its layers: 16 fills of 1024^2 are a few bytes of JSON and 256 MB once decoded. Shapes that
/// are wrong are left for the decoder to name.
std::vector<Problem> documentJsonBudget(const json& doc, const Limits& limits) {
  if (!doc.is_object() || !doc.contains("highlight") || !doc["highlight"].is_object()) return {};
  const json& h = doc["highlight"];
  Document sized;
  if (h.contains("layerSize") && h["layerSize"].is_number_integer()) {
    const long long side = h["layerSize"].get<long long>();
    if (side < 1 || side > kMaxLayerSize) return {};
    sized.highlight.layerSize = static_cast<int>(side);
  }
  if (!h.contains("configs") || !h["configs"].is_array()) return {};
  sized.highlight.configs.resize(std::min<std::size_t>(h["configs"].size(), 1024));
  return checkDocumentBudget(sized, limits);
}

/// Fields of a small request body: every key must be one of `known`.
bool onlyFields(const json& body, std::initializer_list<const char*> known, Response& res) {
  for (const auto& [key, value] : body.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    if (!ok) {
      sendError(res, 400, "bad-message", "unknown field", "/" + key);
      return false;
    }
  }
  return true;
}

std::optional<std::string> stringField(const json& body, const char* key, Response& res,
                                       bool required, std::size_t maxLength = 200) {
  if (!body.contains(key)) {
    if (required) sendError(res, 400, "bad-message", "is required", std::string("/") + key);
    return required ? std::nullopt : std::optional<std::string>("");
  }
  const json& v = body[key];
  if (!v.is_string()) {
    sendError(res, 400, "bad-message", "must be a string", std::string("/") + key);
    return std::nullopt;
  }
  std::string s = v.get<std::string>();
  if (s.size() > maxLength) {
    sendError(res, 400, "bad-message",
              "must be at most " + std::to_string(maxLength) + " bytes long (UTF-8)",
              std::string("/") + key);
    return std::nullopt;
  }
  return s;
}

/// "x,y,z" (or "a,b" ...) as `count` finite numbers.
std::optional<std::vector<double>> numberList(const std::string& text, std::size_t minCount,
                                              std::size_t maxCount) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    double v = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    if (ec != std::errc() || end != part.data() + part.size() || !std::isfinite(v))
      return std::nullopt;
    out.push_back(v);
  }
  if (out.size() < minCount || out.size() > maxCount) return std::nullopt;
  return out;
}

/// REST renders and picks each token has queued or running at once (kStillsPerToken): the
/// rest are refused with 429 at once, so one token cannot fill the render thread's still lane.
constexpr int kStillsPerToken = 2;

struct StillsInFlight {
  std::mutex mutex;
  std::map<std::string, int> perToken;
};

/// Holds one of a token's still places for as long as it lives.
class StillSlot {
 public:
  StillSlot(StillsInFlight& stills, std::string token) : stills_(stills), token_(std::move(token)) {
    std::lock_guard lock(stills_.mutex);
    int& n = stills_.perToken[token_];
    held_ = n < kStillsPerToken;
    if (held_) ++n;
  }
  ~StillSlot() {
    if (!held_) return;
    std::lock_guard lock(stills_.mutex);
    if (auto it = stills_.perToken.find(token_); --it->second == 0) stills_.perToken.erase(it);
  }
  StillSlot(const StillSlot&) = delete;
  StillSlot& operator=(const StillSlot&) = delete;
  explicit operator bool() const { return held_; }

 private:
  StillsInFlight& stills_;
  std::string token_;
  bool held_ = false;
};

void sendStillsBusy(Response& res) {
  res.set_header("Retry-After", "1");
  sendError(res, 429, "rate-limited",
            "this token already has " + std::to_string(kStillsPerToken) +
                " renders or picks under way; ask again when one is answered");
}

struct Context {
  Hub& hub;
  renderer::RenderThread& render;
  RestServerOptions options;
  /// Uploads decoded at once (an image may need 16 bytes a pixel while it is resized, a mesh
  /// about 100 bytes a triangle): the rest wait their turn, so memory stays bounded however many
  /// workers receive one.
  std::counting_semaphore<> imports{2};
  StillsInFlight stills{};
  /// One background thread each (task_runner.h: it leaves the cores to live frames and yields to
  /// their rounds before each job): the encodes of REST stills; the decodes of imports (a
  /// 4000 x 4000 PNG is half a second of CPU, paused between strips while frames are drawn);
  /// the keeping of imported files (a part at a time, likewise).
  ComputePool stillEncoder{1, "stills", ThreadPriority::Background, options.foreground};
  ComputePool importDecoder{1, "import", ThreadPriority::Background, options.foreground};
  ComputePool importStore{1, "import-store", ThreadPriority::Background, options.foreground};
  /// Turntables and contact sheets already made, by document, version and parameters.
  RenderCache turntables{64 << 20};
  /// Render jobs (POST /api/jobs), run one at a time on their own background thread.
  RenderJobs jobs{};
  ComputePool jobRunner{1, "jobs", ThreadPriority::Background, options.foreground};
  /// Set by RestServer::stop: queued jobs then finish at once as failed (503), so that stopping
  /// waits for the one being drawn at most.
  std::atomic<bool> stopping{false};
};

/// Waits for an import slot (up to 30 s, then 503); the slot is freed when the guard goes.
class ImportSlot {
 public:
  explicit ImportSlot(std::counting_semaphore<>& slots)
      : slots_(slots), held_(slots.try_acquire_for(std::chrono::seconds(30))) {}
  ~ImportSlot() {
    if (held_) slots_.release();
  }
  ImportSlot(const ImportSlot&) = delete;
  ImportSlot& operator=(const ImportSlot&) = delete;
  explicit operator bool() const { return held_; }

 private:
  std::counting_semaphore<>& slots_;
  bool held_;
};

void sendBusy(Response& res) {
  res.set_header("Retry-After", "5");
  sendError(res, 503, "busy", "other uploads are being imported; try again in a few seconds");
}

/// Opens the document of the route's first capture for a client holding at least `needed`;
/// writes the error and returns null otherwise.
/// In a cluster a read is answered here whoever owns the document; an edit only by its owner:
/// another live owner's URL comes back as a 307 (the same method and body, there).
/// `writes`: a request that writes with less than the edit token (a comment) is also served by
/// the owner alone.
std::shared_ptr<Session> openFor(Context& ctx, const Request& req, Response& res, Role needed,
                                 bool writes = false) {
  const std::string id = req.matches[1];
  Result<std::shared_ptr<Session>> session =
      needed == Role::Edit || writes ? ctx.hub.open(id) : ctx.hub.openForReading(id);
  if (!session) {
    if (session.error() == kNotFound) {
      sendError(res, 404, kNotFound, "no document with id " + id);
    } else if (session.error() == kMoved) {
      std::optional<OwnerAddress> owner = ctx.hub.ownerOf(id);
      if (owner && !owner->restUrl.empty()) {
        res.set_header("Location", owner->restUrl + req.target);
        sendError(res, 307, kMoved,
                  "another server owns this document: send it to " + owner->restUrl);
      } else {
        res.set_header("Retry-After", "1");
        sendError(res, 503, kMoved, "the document is changing servers; try again in a second");
      }
    } else {
      sendProblems(res, 500, "storage", session.problems());
    }
    return nullptr;
  }
  const std::string token = tokenOf(req);
  if (token.empty()) {
    sendError(res, 401, "unauthorized",
              "this needs the document's token (Authorization: Bearer TOKEN)");
    return nullptr;
  }
  const Role role = session.value()->roleFor(token, ctx.hub.ownerToken());
  if (role == Role::None) {
    sendError(res, 401, "unauthorized", "this token opens nothing here");
    return nullptr;
  }
  if (needed == Role::Edit && role != Role::Edit) {
    sendError(res, 403, "read-only", "a view token cannot change the document");
    return nullptr;
  }
  return session.value();
}

json recordJson(const DocumentRecord& r, bool withTokens) {
  json out = {{"id", r.id}, {"name", r.name}, {"version", r.version}, {"updated_ms", r.updatedMs}};
  if (withTokens) {
    out["edit_token"] = r.editToken;
    out["view_token"] = r.viewToken;
  }
  return out;
}

/// The `size` query parameter, WxH with each side from `minSide` to `maxSide`: nullopt with 400
/// written when it is malformed or out of range, `fallback` when it is absent.
std::optional<std::pair<int, int>> sizeParam(const Request& req, Response& res, int minSide,
                                             int maxSide, std::pair<int, int> fallback,
                                             const char* what = "WxH") {
  if (!req.has_param("size")) return fallback;
  const std::string s = req.get_param_value("size");
  int w = 0, h = 0;
  char x = 0;
  std::stringstream in(s);
  if (!(in >> w >> x >> h) || x != 'x' || !in.eof() || w < minSide || h < minSide || w > maxSide ||
      h > maxSide) {
    sendError(res, 400, "bad-message",
              std::string("must be ") + what + " with sides between " + std::to_string(minSide) +
                  " and " + std::to_string(maxSide),
              "/size");
    return std::nullopt;
  }
  return std::pair{w, h};
}

struct ImageFormat {
  renderer::ImageFileType type;
  const char* mime;
};

/// The `format` query parameter (default png) among png, webp, jpeg (and jpg and exr where
/// `withExr`): nullopt with 400 written for any other.
std::optional<ImageFormat> formatParam(const Request& req, Response& res, bool withExr) {
  const std::string format = req.has_param("format") ? req.get_param_value("format") : "png";
  static const std::map<std::string, ImageFormat> kFormats{
      {"png", {renderer::ImageFileType::Png, "image/png"}},
      {"webp", {renderer::ImageFileType::Webp, "image/webp"}},
      {"jpeg", {renderer::ImageFileType::Jpeg, "image/jpeg"}},
      {"jpg", {renderer::ImageFileType::Jpeg, "image/jpeg"}},
      {"exr", {renderer::ImageFileType::Exr, "image/x-exr"}}};
  const auto f = kFormats.find(format);
  if (f == kFormats.end() || (!withExr && (format == "jpg" || format == "exr"))) {
    sendError(res, 400, "bad-message",
              withExr ? "must be one of: png, webp, jpeg, exr" : "must be one of: png, webp, jpeg",
              "/format");
    return std::nullopt;
  }
  return f->second;
}

/// The view a render or pick request describes, from query parameters (render) or a body
/// (pick). Problems name the parameter.
std::optional<protocol::ViewMessage> viewFromQuery(const Request& req, Response& res,
                                                   protocol::ViewKind& kind) {
  protocol::ViewMessage view;
  kind = protocol::ViewKind::Model;
  if (req.has_param("view")) {
    const std::string v = req.get_param_value("view");
    if (v == "plane") {
      kind = protocol::ViewKind::Plane;
    } else if (v != "model") {
      sendError(res, 400, "bad-message", "must be one of: model, plane", "/view");
      return std::nullopt;
    }
  }
  view.views = {kind};
  const auto size = sizeParam(req, res, protocol::kMinFrameSide, protocol::kMaxFrameSide,
                              {view.width, view.height});
  if (!size) return std::nullopt;
  std::tie(view.width, view.height) = *size;
  if (req.has_param("light")) {
    auto l = numberList(req.get_param_value("light"), 3, 3);
    if (!l || directionProblem(Vec3((*l)[0], (*l)[1], (*l)[2]))) {
      sendError(res, 400, "bad-message", "must be x,y,z: three finite numbers, not all 0",
                "/light");
      return std::nullopt;
    }
    const Vec3 light((*l)[0], (*l)[1], (*l)[2]);
    if (kind == protocol::ViewKind::Plane)
      view.localLight = light;
    else
      view.light = light;
  }
  if (req.has_param("camera")) {
    // yaw,pitch,distance[,fovY[,x,y,z]]: x,y,z the target a panned view looks at.
    auto c = numberList(req.get_param_value("camera"), 3, 7);
    if (!c || c->size() == 5 || c->size() == 6) {
      sendError(res, 400, "bad-message",
                "must be yaw,pitch,distance[,fovY[,x,y,z]]: 3, 4 or 7 finite numbers", "/camera");
      return std::nullopt;
    }
    Camera camera;
    camera.yaw = (*c)[0];
    camera.pitch = (*c)[1];
    camera.distance = (*c)[2];
    if (c->size() > 3) camera.fovY = (*c)[3];
    if (c->size() > 4) camera.target = Vec3((*c)[4], (*c)[5], (*c)[6]);
    std::vector<Problem> problems = validateOp(Document{}, SetCameraOp{camera});
    if (!problems.empty()) {
      sendProblems(res, 400, "bad-message", problems);
      return std::nullopt;
    }
    view.camera = camera;
  }
  return view;
}

// ---- limits -------------------------------------------------------------------------------------

constexpr std::size_t kMaxHeaderCount = 100;
constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

/// The largest body a route takes, checked from Content-Length before the body is read: small
/// JSON bodies get small limits, so that no route buffers more than its largest valid request.
std::size_t bodyLimitFor(const std::string& method, const std::string& path, const Limits& limits) {
  constexpr std::size_t kSmallBody =
      protocol::limits::kMaxSmallBodyBytes;  // rename, duplicate, pick
  auto endsWith = [&](std::string_view tail) { return path.ends_with(tail); };
  if (method == "POST" &&
      (endsWith("/rename") || endsWith("/duplicate") || endsWith("/pick") ||
       endsWith("/named-versions") || endsWith("/restore") || endsWith("/comments") ||
       endsWith("/replies") || endsWith("/resolve") || path.find("/tokens/") != std::string::npos))
    return kSmallBody;
  if (method == "POST" && endsWith("/webhooks")) return kSmallBody;
  if (method == "POST" && path == "/api/fit") return limits.maxFitBodyBytes;
  if (method == "POST" && endsWith("/mesh")) return limits.maxObjBytes;
  if (method == "GET" || method == "DELETE" || method == "HEAD") return 0;
  return limits.maxRestBodyBytes;
}

// ---- connections ------------------------------------------------------------------------------

/// A connection's socket as httplib reads and writes it, with one difference: a client that
/// half-closed its side after a complete request (shutdown(SHUT_WR), as `nc -N` and some proxies
/// do) still gets its answer. httplib 0.11.4's own stream takes a readable end of file for a
/// dead peer before it writes (its is_socket_alive), so that answer was never sent.
class ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(int sock, int readTimeoutMs, int writeTimeoutMs)
      : sock_(sock), readTimeoutMs_(readTimeoutMs), writeTimeoutMs_(writeTimeoutMs) {}

  bool is_readable() const override { return ready(POLLIN, readTimeoutMs_); }
  bool is_writable() const override { return ready(POLLOUT, writeTimeoutMs_); }

  ssize_t read(char* ptr, size_t size) override {
    if (begin_ < end_) {  // httplib reads its request line a byte at a time: serve it from here
      const std::size_t n = std::min(size, end_ - begin_);
      std::memcpy(ptr, buffer_ + begin_, n);
      begin_ += n;
      return static_cast<ssize_t>(n);
    }
    if (!is_readable()) return -1;
    if (size >= sizeof buffer_) return retry([&] { return ::recv(sock_, ptr, size, 0); });
    const ssize_t got = retry([&] { return ::recv(sock_, buffer_, sizeof buffer_, 0); });
    if (got <= 0) return got;
    begin_ = 0;
    end_ = static_cast<std::size_t>(got);
    return read(ptr, size);
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    return retry([&] { return ::send(sock_, ptr, size, MSG_NOSIGNAL); });
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    address(::getpeername, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    address(::getsockname, ip, port);
  }
  socket_t socket() const override { return sock_; }

 private:
  bool ready(short events, int timeoutMs) const {
    pollfd p{sock_, events, 0};
    int n = 0;
    do {
      n = ::poll(&p, 1, timeoutMs);
    } while (n < 0 && errno == EINTR);
    return n > 0 && (p.revents & (events | POLLHUP)) != 0 && (p.revents & POLLNVAL) == 0;
  }
  template <typename F>
  static ssize_t retry(F io) {
    ssize_t n = 0;
    do {
      n = io();
    } while (n < 0 && errno == EINTR);
    return n;
  }
  template <typename F>
  void address(F get, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    ip.clear();
    port = 0;
    if (get(sock_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (a.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
      ::inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
      port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
      ::inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
      port = ntohs(v6->sin6_port);
    }
    ip = text;
  }

  int sock_;
  int readTimeoutMs_;
  int writeTimeoutMs_;
  char buffer_[4096];
  std::size_t begin_ = 0, end_ = 0;
};

/// httplib's server with its connections served by ConnectionStream: one request per connection
/// (the answer says Connection: close), then the socket is closed at once.
class HttpServer final : public httplib::Server {
 private:
  bool process_and_close_socket(socket_t sock) override {
    const int one = 1;
    ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    auto ms = [](time_t sec, time_t usec) { return static_cast<int>(sec * 1000 + usec / 1000); };
    ConnectionStream stream(sock, ms(read_timeout_sec_, read_timeout_usec_),
                            ms(write_timeout_sec_, write_timeout_usec_));
    bool answered = false;
    // Wait for the request as httplib does for a kept-alive one (keep_alive_timeout_sec_).
    pollfd p{sock, POLLIN, 0};
    if (svr_sock_ != INVALID_SOCKET &&
        ::poll(&p, 1, static_cast<int>(keep_alive_timeout_sec_ * 1000)) > 0) {
      bool closed = false;
      answered = process_request(stream, true, closed, nullptr);
    }
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return answered;
  }
};

// ---- routes -------------------------------------------------------------------------------------

using Handler = std::function<void(Context&, const Request&, Response&)>;

struct Route {
  const char* method;
  const char* path;     ///< OpenAPI form
  const char* pattern;  ///< httplib's regex
  Handler handler;
  /// The query parameters it reads besides `token` (every route takes that one); any other is
  /// refused, as an unknown JSON field is, so that a misspelt `sise=64x64` is not ignored.
  std::vector<std::string> query = {};
};

/// The names of the query string's parameters (percent-decoded), as sent.
std::vector<std::string> queryNames(const std::string& target) {
  std::vector<std::string> names;
  const std::size_t q = target.find('?');
  if (q == std::string::npos) return names;
  std::size_t i = q + 1;
  while (i <= target.size()) {
    std::size_t end = target.find('&', i);
    if (end == std::string::npos) end = target.size();
    const std::string part = target.substr(i, end - i);
    if (!part.empty())
      names.push_back(httplib::detail::decode_url(part.substr(0, part.find('=')), true));
    i = end + 1;
  }
  return names;
}

/// False (with 400 written) when the request has a query parameter the route does not read.
bool onlyQuery(const Route& route, const Request& req, Response& res) {
  for (const std::string& name : queryNames(req.target)) {
    if (name == "token" ||
        std::find(route.query.begin(), route.query.end(), name) != route.query.end())
      continue;
    std::string known = "token";
    for (const std::string& k : route.query) known += ", " + k;
    // The pointer escapes as a JSON field's would (RFC 6901).
    std::string pointer = "/";
    for (const char c : name)
      pointer += c == '~' ? std::string("~0") : c == '/' ? "~1" : std::string(1, c);
    sendError(res, 400, "bad-message", "unknown query parameter (this route takes: " + known + ")",
              pointer);
    return false;
  }
  return true;
}

void getConfig(Context& ctx, const Request& req, Response& res) {
  std::string wsUrl = ctx.options.publicWsUrl;
  if (wsUrl.empty()) {
    std::string host = req.get_header_value("Host");
    if (host.empty()) host = ctx.options.host;
    // Host may carry the REST port ("localhost:8080", "[::1]:8080"): keep the name only.
    if (const auto colon = host.rfind(':');
        colon != std::string::npos && host.find(']', colon) == std::string::npos)
      host = host.substr(0, colon);
    wsUrl = "ws://" + host + ":" + std::to_string(ctx.options.wsPort) + "/ws";
  }
  const Limits& l = ctx.hub.limits();
  sendJson(res, 200,
           {{"protocol", protocol::kProtocolVersion},
            {"ws_url", wsUrl},
            {"ws_port", ctx.options.wsPort},
            {"ws_path", "/ws"},
            {"limits",
             // The limits table (protocol/limits.h) as this server applies it.
             {{"max_message_bytes", l.maxMessageBytes},
              {"max_stroke_points", l.maxStrokePoints},
              {"max_brush_points", protocol::limits::kMaxBrushPoints},
              {"max_clients", l.maxClientsPerDocument},
              {"ops_per_second", l.opsPerSecond},
              {"ops_burst", l.opsBurst},
              {"min_frame_side", protocol::limits::kMinFrameSide},
              {"max_frame_side", l.maxFrameSide},
              {"max_body_bytes", l.maxRestBodyBytes},
              {"max_fit_body_bytes", l.maxFitBodyBytes},
              {"max_mesh_bytes", l.maxObjBytes},
              {"max_small_body_bytes", protocol::limits::kMaxSmallBodyBytes},
              {"max_json_values", l.maxJsonValues},
              {"max_image_side", l.maxImageSide},
              {"max_batch_ops", l.maxBatchOps},
              {"max_ops_page", protocol::limits::kMaxOpsPage},
              {"max_name_bytes", protocol::limits::kMaxNameBytes},
              {"max_display_name_bytes", protocol::limits::kMaxDisplayNameBytes},
              {"max_version_name_bytes", protocol::limits::kMaxVersionNameBytes},
              {"max_named_versions", protocol::limits::kMaxNamedVersions},
              {"max_comment_bytes", protocol::limits::kMaxCommentBytes},
              {"max_comments", protocol::limits::kMaxComments},
              {"max_comment_replies", protocol::limits::kMaxCommentReplies},
              {"max_layer_size", protocol::limits::kMaxLayerSize},
              {"max_layer_texels", l.maxLayerTexels},
              {"max_configurations", protocol::limits::kMaxConfigurations},
              {"max_lights", protocol::limits::kMaxLights},
              {"max_control_points", protocol::limits::kMaxControlPoints}}}});
}

void getOpenApi(Context&, const Request&, Response& res) {
  res.set_content(openApiDocument(), "application/json");
}

void getExamples(Context&, const Request&, Response& res) {
  sendJson(res, 200, {{"examples", exampleIds()}});
}

void listDocs(Context& ctx, const Request& req, Response& res) {
  const std::string token = tokenOf(req);
  if (token.empty() || !constantTimeEqual(ctx.hub.ownerToken(), token)) {
    sendError(res, 401, "unauthorized", "listing documents needs the server's owner token");
    return;
  }
  json docs = json::array();
  for (const DocumentRecord& r : ctx.hub.store().listDocuments())
    docs.push_back(recordJson(r, true));
  sendJson(res, 200, {{"documents", std::move(docs)}});
}

/// A new document (from version 0, with new tokens): 201 with its record and tokens.
/// An imported comment's author ids, marked so that they can never be an id this server
/// assigns (`a-...`, `t-...`): nobody becomes a bundle's author by importing it.
std::string importedAuthor(const std::string& id) {
  return "imported:" + id;
}

/// The `comments` of an import (an export bundle's): each as decodeComment reads it, its texts
/// judged as a new comment's, at most kMaxComments. Re-attributed with importedAuthor and put
/// on version 0 (the only version the new document has). Nullopt with 400 or 413 written.
std::optional<std::vector<StoredComment>> importedComments(const json& comments, Response& res) {
  if (!comments.is_array()) {
    sendError(res, 400, "bad-message", "must be an array of comments", "/comments");
    return std::nullopt;
  }
  constexpr std::size_t kMost = protocol::limits::kMaxComments;
  if (comments.size() > kMost) {
    sendError(res, 413, "too-large",
              "must hold at most " + std::to_string(kMost) + " comments, not " +
                  std::to_string(comments.size()),
              "/comments");
    return std::nullopt;
  }
  std::vector<StoredComment> out;
  std::vector<Problem> problems;
  for (std::size_t i = 0; i < comments.size(); ++i) {
    const std::string at = "/comments/" + std::to_string(i);
    Result<protocol::Comment> decoded = protocol::decodeComment(comments[i]);
    if (!decoded) {
      for (Problem& p : prefixed(decoded.problems(), at)) problems.push_back(std::move(p));
      continue;
    }
    protocol::Comment& c = decoded.value();
    for (Problem& p : prefixed(protocol::commentTextProblems(c.text), at + "/text"))
      problems.push_back(std::move(p));
    for (std::size_t r = 0; r < c.replies.size(); ++r)
      for (Problem& p : prefixed(protocol::commentTextProblems(c.replies[r].text),
                                 at + "/replies/" + std::to_string(r) + "/text"))
        problems.push_back(std::move(p));
    c.version = 0;
    c.by.author = importedAuthor(c.by.author);
    if (c.resolution) c.resolution->author = importedAuthor(c.resolution->author);
    for (protocol::CommentReply& r : c.replies) r.by.author = importedAuthor(r.by.author);
    out.push_back(storedCommentOf(c));
  }
  if (!problems.empty()) {
    sendProblems(res, 400, "bad-message", problems);
    return std::nullopt;
  }
  return out;
}

void createAndAnswer(Context& ctx, Response& res, const std::string& name, Document doc,
                     const std::vector<StoredComment>& comments = {}) {
  doc.version = 0;
  if (std::vector<Problem> over = checkDocumentBudget(doc, ctx.hub.limits()); !over.empty())
    return sendProblems(res, 413, "too-large", prefixed(over, "/document"));
  Result<DocumentRecord> made = ctx.hub.create(name, std::move(doc));
  if (!made) return sendProblems(res, 500, "storage", made.problems());
  for (const StoredComment& c : comments) {
    if (Result<std::int64_t> added = ctx.hub.store().addComment(made->id, c); !added) {
      // All or nothing: a document without the comments it was imported with is not kept.
      (void)ctx.hub.remove(made->id);
      return sendProblems(res, 500, "storage", added.problems());
    }
  }
  sendJson(res, 201, recordJson(made.value(), true));
}

void createDoc(Context& ctx, const Request& req, Response& res) {
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"name", "example", "document", "comments"}, res)) return;
  std::optional<std::string> name =
      stringField(*body, "name", res, false, protocol::limits::kMaxNameBytes);
  std::optional<std::string> example = stringField(*body, "example", res, false);
  if (!name || !example) return;
  Document doc;
  if (body->contains("document")) {
    if (!example->empty()) {
      sendError(res, 400, "bad-message", "give either example or document, not both", "/example");
      return;
    }
    if (std::vector<Problem> over = documentJsonBudget((*body)["document"], ctx.hub.limits());
        !over.empty())
      return sendProblems(res, 413, "too-large", prefixed(over, "/document"));
    Result<Document> decoded = protocol::decodeDocument((*body)["document"]);
    if (!decoded) {
      sendProblems(res, 400, "bad-message", prefixed(decoded.problems(), "/document"));
      return;
    }
    doc = std::move(decoded.value());
    if (body->contains("comments")) {
      std::optional<std::vector<StoredComment>> comments =
          importedComments((*body)["comments"], res);
      if (!comments) return;
      const std::string finalName = name->empty() ? doc.name : *name;
      return createAndAnswer(ctx, res, finalName, std::move(doc), *comments);
    }
  } else if (body->contains("comments")) {
    sendError(res, 400, "bad-message", "comments come with a document (an export's bundle)",
              "/comments");
    return;
  } else if (!example->empty()) {
    std::optional<ExampleRecipe> recipe = exampleRecipe(*example);
    if (!recipe) {
      sendError(res, 400, "bad-message", "no example called " + *example, "/example");
      return;
    }
    Result<Document> built = buildRecipe(*recipe);
    if (!built) {
      sendProblems(res, 500, "internal", built.problems());
      return;
    }
    doc = std::move(built.value());
  } else {
    doc = makeDefaultDocument();
    doc.name = "untitled";  // a blank document, not a copy of the example called "default"
  }
  const std::string finalName = name->empty() ? doc.name : *name;
  createAndAnswer(ctx, res, finalName, std::move(doc));
}

void getDoc(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  const DocumentRecord r = session->record();
  std::shared_ptr<const Document> doc = session->snapshot();
  json out = {{"id", r.id},
              {"name", r.name},
              {"version", doc->version},
              {"role", "view"},
              {"document", protocol::encodeDocument(*doc)}};
  // An editor may hand out both links (the studio's share buttons); a viewer learns nothing more.
  if (session->roleFor(tokenOf(req), ctx.hub.ownerToken()) == Role::Edit) {
    out["role"] = "edit";
    out["edit_token"] = r.editToken;
    out["view_token"] = r.viewToken;
  }
  setVersionTag(res, doc->version);
  sendJson(res, 200, out);
}

void replaceDoc(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"document", "author"}, res)) return;
  if (!body->contains("document"))
    return sendError(res, 400, "bad-message", "is required", "/document");
  std::optional<std::string> author =
      stringField(*body, "author", res, false, protocol::limits::kMaxDisplayNameBytes);
  if (!author) return;
  if (std::vector<Problem> over = documentJsonBudget((*body)["document"], ctx.hub.limits());
      !over.empty())
    return sendProblems(res, 413, "too-large", prefixed(over, "/document"));
  Result<Document> decoded = protocol::decodeDocument((*body)["document"]);
  if (!decoded)
    return sendProblems(res, 400, "bad-message", prefixed(decoded.problems(), "/document"));
  OpOutcome out =
      session->replace(std::move(decoded.value()), restAuthor(req, *author), *precondition);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  setVersionTag(res, out.version);
  sendJson(res, 200, {{"id", session->id()}, {"version", out.version}});
}

void deleteDoc(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  OpOutcome refused;
  Result<bool> removed = ctx.hub.remove(session->id(), *precondition, &refused);
  if (!removed) return sendProblems(res, 500, "storage", removed.problems());
  if (!refused.ok && !refused.code.empty())
    return sendRefusal(res, *session, refused.code, refused.problems);
  res.status = 204;
}

void renameDoc(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"name"}, res)) return;
  std::optional<std::string> name =
      stringField(*body, "name", res, true, protocol::limits::kMaxNameBytes);
  if (!name) return;
  if (name->empty()) return sendError(res, 400, "bad-message", "must not be empty", "/name");
  OpOutcome done = session->rename(*name, *precondition);
  if (!done.ok) return sendRefusal(res, *session, done.code, done.problems);
  setVersionTag(res, done.version);
  sendJson(res, 200, recordJson(session->record(), false));
}

/// POST /api/docs/{id}/tokens/{edit|view}: the owner revokes a share link.
void rotateToken(Context& ctx, const Request& req, Response& res) {
  const std::string token = tokenOf(req);
  if (token.empty() || !constantTimeEqual(ctx.hub.ownerToken(), token))
    return sendError(res, 401, "unauthorized", "revoking a link needs the server's owner token");
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  if (!req.body.empty()) {
    std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
    if (!body || !onlyFields(*body, {}, res)) return;
  }
  const std::string which = req.matches[2];
  if (which != "edit" && which != "view")
    return sendError(res, 404, "not-found", "the tokens are edit and view", "/kind");
  Result<std::string> fresh = session->rotateToken(which == "edit" ? Grant::Edit : Grant::View);
  if (!fresh) return sendProblems(res, 500, "storage", fresh.problems());
  sendJson(res, 200, recordJson(session->record(), true));
}

// ---- webhooks (docs/protocol.md, "Webhooks") ------------------------------------------------

/// A document's webhooks are its owner's: the server's owner token, and the document. Null with
/// the answer written otherwise.
std::shared_ptr<Session> openForWebhooks(Context& ctx, const Request& req, Response& res) {
  const std::string token = tokenOf(req);
  if (token.empty() || !constantTimeEqual(ctx.hub.ownerToken(), token)) {
    sendError(res, 401, "unauthorized", "webhooks need the server's owner token");
    return nullptr;
  }
  if (!ctx.options.webhooks) {
    sendError(res, 404, "not-found", "this server keeps no webhooks");
    return nullptr;
  }
  // Any node of a cluster answers: a hook is not the document's state (no lease needed).
  return openFor(ctx, req, res, Role::View);
}

json webhookJson(const Webhook& hook, const Webhooks& hooks, bool withSecret) {
  const WebhookStatus status = hooks.sender().status(hook.id).value_or(WebhookStatus{});
  json out = {{"id", hook.id},
              {"url", hook.url},
              {"events", hook.events},
              {"created_ms", hook.createdMs},
              // This process's deliveries since it started (not kept in the store).
              {"deliveries",
               {{"delivered", status.deliveries},
                {"failed", status.failures},
                {"last_status", status.lastStatus},
                {"last_error", status.lastError},
                {"last_ms", status.lastMs}}}};
  if (withSecret) out["secret"] = hook.secret;
  return out;
}

void listWebhooks(Context& ctx, const Request& req, Response& res) {
  auto session = openForWebhooks(ctx, req, res);
  if (!session) return;
  json hooks = json::array();
  for (const Webhook& hook : ctx.options.webhooks->list(session->id()))
    hooks.push_back(webhookJson(hook, *ctx.options.webhooks, false));
  sendJson(res, 200, {{"webhooks", std::move(hooks)}});
}

void createWebhook(Context& ctx, const Request& req, Response& res) {
  auto session = openForWebhooks(ctx, req, res);
  if (!session) return;
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"url", "events"}, res)) return;
  std::optional<std::string> url =
      stringField(*body, "url", res, true, protocol::limits::kMaxWebhookUrlBytes);
  if (!url) return;
  if (!body->contains("events"))
    return sendError(res, 400, "bad-message", "is required", "/events");
  const json& list = (*body)["events"];
  if (!list.is_array() || list.size() > std::size(kWebhookEvents))
    return sendError(
        res, 400, "bad-message",
        "must be an array of at most " + std::to_string(std::size(kWebhookEvents)) + " event names",
        "/events");
  std::vector<std::string> events;
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (!list[i].is_string())
      return sendError(res, 400, "bad-message", "must be a string", "/events/" + std::to_string(i));
    events.push_back(list[i].get<std::string>());
  }
  Webhooks::Added made = ctx.options.webhooks->add(session->id(), *url, events);
  switch (made.refusal) {
    case Webhooks::Refusal::None:
      return sendJson(res, 201, webhookJson(made.hook, *ctx.options.webhooks, true));
    case Webhooks::Refusal::BadField:
      return sendProblems(res, 400, "bad-message", made.problems);
    case Webhooks::Refusal::Budget:
      return sendProblems(res, 413, "too-large", made.problems);
    case Webhooks::Refusal::Storage:
      return sendProblems(res, 500, "storage", made.problems);
  }
}

void deleteWebhook(Context& ctx, const Request& req, Response& res) {
  auto session = openForWebhooks(ctx, req, res);
  if (!session) return;
  std::int64_t hookId = 0;
  const std::string v = req.matches[2];
  if (std::from_chars(v.data(), v.data() + v.size(), hookId).ec != std::errc())
    return sendError(res, 404, "not-found", "no such webhook", "/webhook");
  Result<bool> removed = ctx.options.webhooks->remove(session->id(), hookId);
  if (!removed) return sendProblems(res, 500, "storage", removed.problems());
  if (!removed.value())
    return sendError(res, 404, "not-found", "this document has no webhook " + v, "/webhook");
  res.status = 204;
}

void duplicateDoc(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  json body = json::object();
  if (!req.body.empty()) {
    std::optional<json> parsed = bodyJson(req, res, ctx.hub.limits());
    if (!parsed) return;
    body = *parsed;
  }
  if (!onlyFields(body, {"name"}, res)) return;
  std::optional<std::string> name =
      stringField(body, "name", res, false, protocol::limits::kMaxNameBytes);
  if (!name) return;
  createAndAnswer(ctx, res, name->empty() ? session->record().name + " (copy)" : *name,
                  *session->snapshot());
}

void postOps(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"op", "ops", "author"}, res)) return;
  std::optional<std::string> author =
      stringField(*body, "author", res, false, protocol::limits::kMaxDisplayNameBytes);
  if (!author) return;
  std::vector<Op> ops;
  std::vector<Problem> problems;
  auto decodeOne = [&](const json& j, const std::string& pointer) {
    Result<Op> op = protocol::decodeOp(j);
    if (op)
      ops.push_back(std::move(op.value()));
    else
      for (Problem& p : prefixed(op.problems(), pointer)) problems.push_back(std::move(p));
  };
  if (body->contains("op") == body->contains("ops"))
    return sendError(res, 400, "bad-message", "give exactly one of op and ops", "/op");
  if (body->contains("op")) {
    decodeOne((*body)["op"], "/op");
  } else {
    const json& list = (*body)["ops"];
    if (!list.is_array()) return sendError(res, 400, "bad-message", "must be an array", "/ops");
    if (list.size() > ctx.hub.limits().maxBatchOps)
      return sendError(res, 400, "bad-message",
                       "must hold at most " + std::to_string(ctx.hub.limits().maxBatchOps) +
                           " ops, not " + std::to_string(list.size()),
                       "/ops");
    for (std::size_t i = 0; i < list.size(); ++i) decodeOne(list[i], "/ops/" + std::to_string(i));
  }
  if (!problems.empty()) return sendProblems(res, 400, "bad-message", problems);
  for (std::size_t i = 0; i < ops.size(); ++i)
    if (std::vector<Problem> limits = ctx.hub.checkOpLimits(ops[i], session->id()); !limits.empty())
      return sendProblems(res, 400, "invalid-op",
                          prefixed(limits, body->contains("op") ? std::string("/op")
                                                                : "/ops/" + std::to_string(i)));
  Session::BatchOutcome out = session->applyBatch(restAuthor(req, *author), ops, *precondition);
  if (!out.ok) {
    // A single op's pointers say "/ops/0"; the request said "op".
    if (body->contains("op"))
      for (Problem& p : out.problems)
        if (p.pointer.rfind("/ops/0", 0) == 0) p.pointer = "/op" + p.pointer.substr(6);
    return sendRefusal(res, *session, out.code, out.problems);
  }
  json fits = json::array();
  for (const auto& f : out.fits) fits.push_back(f ? protocol::encodeFitReport(*f) : json(nullptr));
  const std::uint64_t version =
      out.versions.empty() ? session->snapshot()->version : out.versions.back();
  setVersionTag(res, version);
  sendJson(res, 200, {{"versions", out.versions}, {"version", version}, {"fits", std::move(fits)}});
}

std::optional<std::uint64_t> unsignedParam(const Request& req, const char* name, Response& res,
                                           std::uint64_t fallback) {
  if (!req.has_param(name)) return fallback;
  const std::string s = req.get_param_value(name);
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) {
    sendError(res, 400, "bad-message", "must be a non-negative integer", std::string("/") + name);
    return std::nullopt;
  }
  return v;
}

/// GET /api/docs/{id}/ops: a page holds 1,000 entries unless `limit` says otherwise, at most
/// kMaxOpsPage.
constexpr std::uint64_t kDefaultOpsPage = 1000;
constexpr std::uint64_t kMaxOpsPage = protocol::limits::kMaxOpsPage;

void listOps(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  auto since = unsignedParam(req, "since", res, 0);
  if (!since) return;
  // A limit past the page's maximum is refused, not cut: a client that asked for 10,001 and got
  // 10,000 would take a full page for the end of the log.
  auto limit = unsignedParam(req, "limit", res, kDefaultOpsPage);
  if (!limit) return;
  if (*limit < 1 || *limit > kMaxOpsPage)
    return sendError(res, 400, "bad-message",
                     "must be an integer between 1 and " + std::to_string(kMaxOpsPage), "/limit");
  json ops = json::array();
  for (const LogEntry& e :
       ctx.hub.store().log(session->id(), *since, UINT64_MAX, *limit, LogColumns::Op)) {
    Result<json> op = protocol::parseJson(e.op);
    ops.push_back({{"version", e.version},
                   {"author", e.author},
                   {"name", e.authorName},
                   {"seq", e.clientSeq},
                   {"kind", logKindName(e.kind)},
                   {"op", op ? op.value() : json(nullptr)},
                   {"time_ms", e.timeMs}});
  }
  sendJson(res, 200, {{"ops", std::move(ops)}, {"version", session->snapshot()->version}});
}

void docAtVersion(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  std::uint64_t version = 0;
  const std::string v = req.matches[2];
  if (std::from_chars(v.data(), v.data() + v.size(), version).ec != std::errc())
    return sendError(res, 400, "bad-message", "must be a version number", "/version");
  Result<Document> doc = ctx.hub.documentAt(session->id(), version);
  if (!doc) {
    if (doc.problems().front().pointer == "/version")
      return sendProblems(res, 404, "not-found", doc.problems());
    return sendProblems(res, 500, "storage", doc.problems());
  }
  setVersionTag(res, version);
  sendJson(res, 200,
           {{"id", session->id()},
            {"version", version},
            {"document", protocol::encodeDocument(doc.value())}});
}

// ---- named versions ---------------------------------------------------------------------------

json namedJson(const NamedVersion& n) {
  return {{"name", n.name},
          {"version", n.version},
          {"author", n.author},
          {"author_name", n.authorName},
          {"time_ms", n.timeMs}};
}

/// The version a query parameter names (`version` of render, turntable, contact-sheet, export
/// and shader; `a` and `b` of compare): digits are a version number, anything else the name of a
/// named version (versionNameProblems keeps names from being digits alone); `current` when the
/// parameter is absent. Nullopt with the answer written: 400 for a value that cannot be a name,
/// 404 for a number past `current` or a name no version of the document has; the pointer is
/// /PARAM.
std::optional<std::uint64_t> versionParam(Context& ctx, const Request& req, Response& res,
                                          const Session& session, const char* param,
                                          std::uint64_t current) {
  if (!req.has_param(param)) return current;
  const std::string pointer = std::string("/") + param;
  const std::string value = req.get_param_value(param);
  const bool digits = !value.empty() && std::all_of(value.begin(), value.end(),
                                                    [](char c) { return c >= '0' && c <= '9'; });
  if (digits) {
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || v > current) {
      sendError(
          res, 404, kNotFound,
          "no version " + value + " (the document is at version " + std::to_string(current) + ")",
          pointer);
      return std::nullopt;
    }
    return v;
  }
  if (std::vector<Problem> bad = versionNameProblems(value); !bad.empty()) {
    sendError(
        res, 400, "bad-message",
        "must be a version number or the name of a named version: a name " + bad.front().message,
        pointer);
    return std::nullopt;
  }
  std::optional<NamedVersion> named = ctx.hub.store().namedVersion(session.id(), value);
  if (!named) {
    sendError(res, 404, kNotFound,
              "no version of this document is named '" + value + "' (GET /api/docs/" +
                  session.id() + "/named-versions lists the names)",
              pointer);
    return std::nullopt;
  }
  return named->version;
}

/// The document a read asks for with `param` (versionParam): the live one at its current
/// version, else rebuilt from the store. Null with the answer written.
std::shared_ptr<const Document> documentFromQuery(Context& ctx, const Request& req, Response& res,
                                                  const Session& session, const char* param) {
  std::shared_ptr<const Document> current = session.snapshot();
  const std::optional<std::uint64_t> version =
      versionParam(ctx, req, res, session, param, current->version);
  if (!version) return nullptr;
  if (*version == current->version) return current;
  Result<Document> doc = ctx.hub.documentAt(session.id(), *version);
  if (!doc) {
    if (doc.problems().front().pointer == "/version")
      sendError(res, 404, kNotFound,
                "no version " + std::to_string(*version) + " (the document is at version " +
                    std::to_string(current->version) + ")",
                std::string("/") + param);
    else
      sendProblems(res, 500, "storage", doc.problems());
    return nullptr;
  }
  return std::make_shared<const Document>(std::move(doc.value()));
}

/// GET /api/docs/{id}/named-versions: every name, by version.
void listNamedVersions(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  const std::uint64_t current = session->snapshot()->version;
  json names = json::array();
  for (const NamedVersion& n : ctx.hub.store().namedVersions(session->id()))
    names.push_back(namedJson(n));
  sendJson(res, 200, {{"named_versions", std::move(names)}, {"version", current}});
}

/// POST /api/docs/{id}/named-versions {"name", "version"?, "author"?}: 201 with the name.
void createNamedVersion(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"name", "version", "author"}, res)) return;
  std::optional<std::string> name =
      stringField(*body, "name", res, true, protocol::limits::kMaxVersionNameBytes);
  if (!name) return;
  std::optional<std::uint64_t> version;
  if (body->contains("version")) {
    const json& v = (*body)["version"];
    // An integer, 3.0 counting as 3 (docs/protocol.md, Conventions).
    const bool integral =
        v.is_number_unsigned() || (v.is_number_integer() && v.get<long long>() >= 0) ||
        (v.is_number_float() && v.get<double>() >= 0 && v.get<double>() < 0x1p53 &&
         v.get<double>() == std::floor(v.get<double>()));
    if (!integral)
      return sendError(res, 400, "bad-message",
                       "must be a version number (an integer from 0 to the document's version)",
                       "/version");
    version =
        v.is_number_float() ? static_cast<std::uint64_t>(v.get<double>()) : v.get<std::uint64_t>();
  }
  std::optional<std::string> author =
      stringField(*body, "author", res, false, protocol::limits::kMaxDisplayNameBytes);
  if (!author) return;
  NameOutcome out = session->nameVersion(*name, version, restAuthor(req, *author), *precondition);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  setVersionTag(res, session->snapshot()->version);  // no version made: the one it found
  sendJson(res, 201, namedJson(out.named));
}

/// DELETE /api/docs/{id}/named-versions/{name}: 204.
void deleteNamedVersion(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  NameOutcome out = session->unnameVersion(req.matches[2], *precondition);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  res.status = 204;
}

/// POST /api/docs/{id}/versions/{version}/restore {"author"?}: the document at that version
/// becomes the current one as a new version: one set-document op through the ops' own path (one
/// undo step for its author; an `op` message to every client).
void restoreVersion(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition) return;
  json body = json::object();
  if (!req.body.empty()) {
    std::optional<json> parsed = bodyJson(req, res, ctx.hub.limits());
    if (!parsed) return;
    body = *parsed;
  }
  if (!onlyFields(body, {"author"}, res)) return;
  std::optional<std::string> author =
      stringField(body, "author", res, false, protocol::limits::kMaxDisplayNameBytes);
  if (!author) return;
  const std::string v = req.matches[2];
  const std::uint64_t current = session->snapshot()->version;
  std::uint64_t version = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), version);
  if (ec != std::errc() || version > current)
    return sendError(
        res, 404, kNotFound,
        "no version " + v + " (the document is at version " + std::to_string(current) + ")",
        "/version");
  // Checked again on the actor, where nothing comes between it and the write; here it spares
  // rebuilding the version for a write that would be refused.
  if (!preconditionHoldsNow(*session, *precondition, res)) return;
  Result<Document> doc = ctx.hub.documentAt(session->id(), version);
  if (!doc) return sendProblems(res, 500, "storage", doc.problems());
  Op op =
      SetDocumentOp{std::move(doc->description), std::move(doc->scene), std::move(doc->highlight)};
  // Whatever stops the op is about the version asked for, the one field of the request.
  auto atVersion = [&](std::vector<Problem> problems) {
    for (Problem& p : problems) {
      p.message = "version " + v + (p.pointer.empty() ? "" : " " + p.pointer) + ": " + p.message;
      p.pointer = "/version";
    }
    return problems;
  };
  if (std::vector<Problem> limits = ctx.hub.checkOpLimits(op, session->id()); !limits.empty())
    return sendProblems(res, 400, "invalid-op", atVersion(std::move(limits)));
  Session::BatchOutcome out =
      session->applyBatch(restAuthor(req, *author), {std::move(op)}, *precondition);
  if (!out.ok) {
    if (out.code == kPreconditionFailed || out.code == kMoved || out.code == "storage")
      return sendRefusal(res, *session, out.code, out.problems);
    for (Problem& p : out.problems)
      if (p.pointer.rfind("/ops/0", 0) == 0) p.pointer = p.pointer.substr(6);
    return sendRefusal(res, *session, out.code, atVersion(std::move(out.problems)));
  }
  setVersionTag(res, out.versions.back());
  sendJson(res, 200,
           {{"id", session->id()}, {"version", out.versions.back()}, {"restored", version}});
}

// ---- comments -----------------------------------------------------------------------------------

/// The comment the route's second capture names: its id, or nullopt with 404 written (an id
/// that cannot be one names no comment).
std::optional<std::int64_t> commentIdOf(const Request& req, Response& res) {
  const std::string text = req.matches[2];
  std::int64_t id = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (ec != std::errc() || end != text.data() + text.size() || id <= 0) {
    sendError(res, 404, kNotFound, "this document has no comment " + text, "/comment");
    return std::nullopt;
  }
  return id;
}

/// A comment write's body: its known fields only, its `text` (when `withText`) judged by
/// commentTextProblems at /text, and the writer's display name from `author` (display only:
/// the id is the token's). Nullopt with 400 written.
struct CommentBody {
  json body;
  std::string text;
  Author author;
};
std::optional<CommentBody> commentBodyOf(Context& ctx, const Request& req, Response& res,
                                         std::initializer_list<const char*> fields, bool withText) {
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, fields, res)) return std::nullopt;
  CommentBody out;
  if (withText) {
    std::optional<std::string> text =
        stringField(*body, "text", res, true, protocol::limits::kMaxCommentBytes);
    if (!text) return std::nullopt;
    if (std::vector<Problem> bad = protocol::commentTextProblems(*text); !bad.empty()) {
      sendProblems(res, 400, "bad-message", prefixed(bad, "/text"));
      return std::nullopt;
    }
    out.text = std::move(*text);
  }
  std::optional<std::string> author =
      stringField(*body, "author", res, false, protocol::limits::kMaxDisplayNameBytes);
  if (!author) return std::nullopt;
  out.author = restAuthor(req, *author);
  out.body = std::move(*body);
  return out;
}

void sendComment(Response& res, int status, const CommentOutcome& out) {
  sendJson(res, status, protocol::encodeComment(out.comment));
}

/// GET /api/docs/{id}/comments?state=open|resolved|all: the comments with their threads,
/// oldest first.
void listComments(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  const std::string state = req.has_param("state") ? req.get_param_value("state") : "all";
  if (state != "all" && state != "open" && state != "resolved")
    return sendError(res, 400, "bad-message", "must be open, resolved or all", "/state");
  json comments = json::array();
  for (const StoredComment& c : ctx.hub.store().comments(session->id())) {
    if ((state == "open" && c.resolved) || (state == "resolved" && !c.resolved)) continue;
    comments.push_back(protocol::encodeComment(commentOf(c)));
  }
  sendJson(res, 200,
           {{"comments", std::move(comments)}, {"version", session->snapshot()->version}});
}

/// POST /api/docs/{id}/comments {"text", "pin", "author"?}: 201 with the comment. Any token of
/// the document may comment (mayComment).
void createComment(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View, true);
  if (!session) return;
  std::optional<CommentBody> body = commentBodyOf(ctx, req, res, {"text", "pin", "author"}, true);
  if (!body) return;
  if (!body->body.contains("pin")) return sendError(res, 400, "bad-message", "is required", "/pin");
  Result<protocol::CommentPin> pin = protocol::decodeCommentPin(body->body["pin"]);
  if (!pin) return sendProblems(res, 400, "bad-message", prefixed(pin.problems(), "/pin"));
  CommentOutcome out = session->addComment(body->author, body->text, pin.value());
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  sendComment(res, 201, out);
}

/// POST /api/docs/{id}/comments/{comment}/replies {"text", "author"?}: 201 with the comment.
void replyToComment(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View, true);
  if (!session) return;
  std::optional<std::int64_t> comment = commentIdOf(req, res);
  if (!comment) return;
  std::optional<CommentBody> body = commentBodyOf(ctx, req, res, {"text", "author"}, true);
  if (!body) return;
  CommentOutcome out = session->replyToComment(body->author, *comment, body->text);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  sendComment(res, 201, out);
}

/// POST /api/docs/{id}/comments/{comment}/resolve {"resolved"?: true, "author"?}: 200 with the
/// comment (`"resolved": false` reopens it).
void resolveComment(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View, true);
  if (!session) return;
  std::optional<std::int64_t> comment = commentIdOf(req, res);
  if (!comment) return;
  std::optional<CommentBody> body = commentBodyOf(ctx, req, res, {"resolved", "author"}, false);
  if (!body) return;
  bool resolved = true;
  if (body->body.contains("resolved")) {
    if (!body->body["resolved"].is_boolean())
      return sendError(res, 400, "bad-message", "must be true or false", "/resolved");
    resolved = body->body["resolved"].get<bool>();
  }
  CommentOutcome out = session->resolveComment(body->author, *comment, resolved);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  sendComment(res, 200, out);
}

/// DELETE /api/docs/{id}/comments/{comment}: 204. Its author (the same token), or the edit or
/// owner token.
void deleteComment(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View, true);
  if (!session) return;
  std::optional<std::int64_t> comment = commentIdOf(req, res);
  if (!comment) return;
  const Role role = session->roleFor(tokenOf(req), ctx.hub.ownerToken());
  CommentOutcome out = session->deleteComment(restAuthor(req, ""), role, *comment);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  res.status = 204;
}

void renderStill(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  protocol::ViewKind kind{};
  std::optional<protocol::ViewMessage> view = viewFromQuery(req, res, kind);
  if (!view) return;
  const std::optional<ImageFormat> f = formatParam(req, res, true);
  if (!f) return;
  renderer::RenderRequest request = renderRequestFor(*view, kind);
  request.srgb8 = f->type != renderer::ImageFileType::Exr;
  std::shared_ptr<const Document> doc = documentFromQuery(ctx, req, res, *session, "version");
  if (!doc) return;
  const auto type = f->type;
  // Only the draw runs on the render thread; encoding happens here, on this worker, so a slow
  // PNG does not hold up every WebSocket frame queued behind it.
  // Stills take the render thread's still lane, in this token's queue (see RenderThread): live
  // views keep their frame rate however many stills are asked for.
  StillSlot slot(ctx.stills, tokenOf(req));
  if (!slot) return sendStillsBusy(res);
  Result<renderer::Frame> frame =
      ctx.render
          .submitStill(
              [doc, request](renderer::Renderer& r) -> Result<renderer::Frame> {
                if (Result<bool> set = r.setDocument(*doc); !set) return set.problems();
                return r.render(request);
              },
              tokenOf(req))
          .get();
  if (!frame) return sendProblems(res, 500, "render", frame.problems());
  // Encoded on the stills' own low-priority thread: on cores that also draw live frames, a
  // flood of large PNG encodes yields to them.
  Result<std::vector<std::uint8_t>> encoded =
      submit(ctx.stillEncoder, [&]() -> Result<std::vector<std::uint8_t>> {
        if (request.srgb8)
          return renderer::encodeImage(
              type, renderer::ImageRgba8{frame->width, frame->height, std::move(frame->rgba8)});
        return renderer::encodeImage(
            type, renderer::ImageRgbaF{frame->width, frame->height, std::move(frame->rgbaF)});
      }).get();
  if (!encoded) return sendProblems(res, 500, "render", encoded.problems());
  res.set_header("X-Glint-Version", std::to_string(doc->version));
  res.set_content(std::string(encoded->begin(), encoded->end()), f->mime);
}

/// The answer of a review render (turntable, contact sheet) kept under `key` in the cache, or
/// drawn now: `draw` in one job of the render thread's still lane (one upload of the document
/// and one program for every picture; live views keep their own lane), `encode` on the stills'
/// background thread, the bytes kept. Headers: X-Glint-Version, `headers`, X-Glint-Cache.
template <typename Draw, typename Encode>
void answerReviewRender(Context& ctx, const Request& req, Response& res, const std::string& key,
                        std::uint64_t version, const char* mime,
                        const std::vector<std::pair<std::string, std::string>>& headers, Draw draw,
                        Encode encode) {
  auto answer = [&](const std::shared_ptr<const std::string>& body, bool hit) {
    res.set_header("X-Glint-Version", std::to_string(version));
    for (const auto& [name, value] : headers) res.set_header(name.c_str(), value);
    res.set_header("X-Glint-Cache", hit ? "hit" : "miss");
    res.set_content(*body, mime);
  };
  if (auto kept = ctx.turntables.find(key)) return answer(kept, true);
  StillSlot slot(ctx.stills, tokenOf(req));
  if (!slot) return sendStillsBusy(res);
  auto drawn = ctx.render.submitStill(std::move(draw), tokenOf(req)).get();
  if (!drawn) return sendProblems(res, 500, "render", drawn.problems());
  Result<std::vector<std::uint8_t>> encoded =
      submit(ctx.stillEncoder, [&]() { return encode(drawn.value()); }).get();
  if (!encoded) return sendProblems(res, 500, "render", encoded.problems());
  auto body = std::make_shared<const std::string>(encoded->begin(), encoded->end());
  ctx.turntables.put(key, body);
  answer(body, false);
}

/// GET /api/docs/{id}/turntable: its limits, checked before anything is drawn. 36 frames of
/// 1024x1024 is about 4 s of llvmpipe and WebP on this project's 2-core machine.
constexpr int kMaxTurntableFrames = 120;
constexpr int kMaxTurntableSide = 1024;
constexpr std::int64_t kMaxTurntablePixels = std::int64_t{36} * 1024 * 1024;

void turntable(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  renderer::TurntableSpec spec;
  if (req.has_param("orbit")) {
    const std::string orbit = req.get_param_value("orbit");
    if (orbit == "light")
      spec.orbit = renderer::TurntableOrbit::Light;
    else if (orbit != "camera")
      return sendError(res, 400, "bad-message", "must be camera or light", "/orbit");
  }
  auto frames = unsignedParam(req, "frames", res, 36);
  if (!frames) return;
  if (*frames < 2 || *frames > kMaxTurntableFrames)
    return sendError(res, 400, "bad-message",
                     "must be an integer between 2 and " + std::to_string(kMaxTurntableFrames),
                     "/frames");
  spec.frames = static_cast<int>(*frames);
  const auto size =
      sizeParam(req, res, protocol::kMinFrameSide, kMaxTurntableSide, {spec.width, spec.height});
  if (!size) return;
  std::tie(spec.width, spec.height) = *size;
  if (std::int64_t{spec.frames} * spec.width * spec.height > kMaxTurntablePixels)
    return sendError(res, 400, "bad-message",
                     "frames x width x height must be at most " +
                         std::to_string(kMaxTurntablePixels) + " pixels (36 frames of 1024x1024)",
                     "/frames");
  auto frameMs = unsignedParam(req, "frame_ms", res, 40);
  if (!frameMs) return;
  if (*frameMs < 10 || *frameMs > 10000)
    return sendError(res, 400, "bad-message", "must be an integer between 10 and 10000",
                     "/frame_ms");
  auto quality = unsignedParam(req, "quality", res, 80);
  if (!quality) return;
  if (*quality > 100)
    return sendError(res, 400, "bad-message", "must be an integer between 0 and 100", "/quality");

  std::shared_ptr<const Document> doc = documentFromQuery(ctx, req, res, *session, "version");
  if (!doc) return;
  const std::string key = session->id() + "@" + std::to_string(doc->version) + "/" +
                          (spec.orbit == renderer::TurntableOrbit::Light ? "light" : "camera") +
                          "/" + std::to_string(spec.frames) + "/" + std::to_string(spec.width) +
                          "x" + std::to_string(spec.height) + "/" + std::to_string(*frameMs) + "/" +
                          std::to_string(*quality);
  const renderer::AnimationOptions options{static_cast<int>(*frameMs), static_cast<float>(*quality),
                                           2};
  answerReviewRender(
      ctx, req, res, key, doc->version, "image/webp",
      {{"X-Glint-Frames", std::to_string(spec.frames)}},
      [doc, spec](renderer::Renderer& r) { return renderTurntable(r, *doc, spec); },
      [&](const std::vector<renderer::ImageRgba8>& frames) {
        return renderer::encodeAnimatedWebp(frames, options);
      });
}

/// GET /api/docs/{id}/contact-sheet: its limits, checked before anything is drawn.
constexpr int kMaxContactSheetCount = 8;  // lights and views each
constexpr int kMinContactSheetCell = 64;
constexpr int kMaxContactSheetCell = 512;

void contactSheet(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  renderer::ContactSheetSpec spec;
  for (auto [name, target] : {std::pair{"lights", &spec.lights}, std::pair{"views", &spec.views}}) {
    auto n = unsignedParam(req, name, res, 5);
    if (!n) return;
    if (*n < 1 || *n > kMaxContactSheetCount)
      return sendError(res, 400, "bad-message",
                       "must be an integer between 1 and " + std::to_string(kMaxContactSheetCount),
                       std::string("/") + name);
    *target = static_cast<int>(*n);
  }
  const auto size = sizeParam(req, res, kMinContactSheetCell, kMaxContactSheetCell,
                              {spec.cellWidth, spec.cellHeight}, "WxH (one cell)");
  if (!size) return;
  std::tie(spec.cellWidth, spec.cellHeight) = *size;
  const std::optional<ImageFormat> f = formatParam(req, res, false);
  if (!f) return;
  const std::string format = req.has_param("format") ? req.get_param_value("format") : "png";

  std::shared_ptr<const Document> doc = documentFromQuery(ctx, req, res, *session, "version");
  if (!doc) return;
  const std::string key = session->id() + "@" + std::to_string(doc->version) + "/sheet/" +
                          std::to_string(spec.lights) + "x" + std::to_string(spec.views) + "/" +
                          std::to_string(spec.cellWidth) + "x" + std::to_string(spec.cellHeight) +
                          "/" + format;
  const auto type = f->type;
  answerReviewRender(
      ctx, req, res, key, doc->version, f->mime, {},
      [doc, spec](renderer::Renderer& r) { return renderContactSheet(r, *doc, spec); },
      [type](const renderer::ImageRgba8& sheet) {
        // A review image, large and flat-backed: zlib (and WebP lossless) at their fastest
        // level, about 3x quicker than the stills' level 6 for a file a few percent larger.
        renderer::WriteOptions fast;
        fast.losslessLevel = 1;
        return renderer::encodeImage(type, sheet, fast);
      });
}

/// The other document of a compare (`b_doc`), opened for reading once the caller has shown it may
/// view it: with `b_token`, that document's own edit or view token, or else with the request's
/// token (the owner's opens every document). Nobody compares against a document they cannot view.
/// Null with the answer written: 400 for an id no document can have (/b_doc), 404 for no such
/// document (/b_doc), 401 when the token opens nothing there (/b_token).
std::shared_ptr<Session> otherDocumentFor(Context& ctx, const Request& req, Response& res) {
  const std::string id = req.get_param_value("b_doc");
  const bool plain =
      !id.empty() && id.size() <= 128 && std::all_of(id.begin(), id.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
      });
  if (!plain) {
    sendError(res, 400, "bad-message", "must be a document id: 1 to 128 letters, digits, - and _",
              "/b_doc");
    return nullptr;
  }
  Result<std::shared_ptr<Session>> other = ctx.hub.openForReading(id);
  if (!other) {
    if (other.error() == kNotFound)
      sendError(res, 404, kNotFound, "no document with id " + id, "/b_doc");
    else
      sendProblems(res, 500, "storage", other.problems());
    return nullptr;
  }
  const std::string token =
      req.has_param("b_token") ? req.get_param_value("b_token") : tokenOf(req);
  if (token.empty() || other.value()->roleFor(token, ctx.hub.ownerToken()) == Role::None) {
    sendError(res, 401, "unauthorized",
              "this token opens nothing in document " + id +
                  ": give b_token, that document's edit or view token",
              "/b_token");
    return nullptr;
  }
  return other.value();
}

/// GET /api/docs/{id}/compare: versions a and b of the document under one light and camera, or
/// version a of it and version b of another document (`b_doc`: otherDocumentFor).
void compareVersions(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  if (req.has_param("b_token") && !req.has_param("b_doc"))
    return sendError(res, 400, "bad-message",
                     "is the token of the document b_doc names; give b_doc too", "/b_token");
  std::shared_ptr<Session> other = session;
  if (req.has_param("b_doc")) {
    other = otherDocumentFor(ctx, req, res);
    if (!other) return;
  }
  protocol::ViewKind kind{};
  std::optional<protocol::ViewMessage> view = viewFromQuery(req, res, kind);
  if (!view) return;
  std::shared_ptr<const Document> docs[2];
  std::uint64_t versions[2] = {0, 0};
  const char* names[2] = {"a", "b"};
  for (int k = 0; k < 2; ++k) {
    docs[k] = documentFromQuery(ctx, req, res, k == 0 ? *session : *other, names[k]);
    if (!docs[k]) return;
    versions[k] = docs[k]->version;
  }
  renderer::CompareLayout layout = renderer::CompareLayout::Side;
  if (req.has_param("layout")) {
    const std::string l = req.get_param_value("layout");
    if (l == "heat")
      layout = renderer::CompareLayout::Heat;
    else if (l == "wipe")
      layout = renderer::CompareLayout::Wipe;
    else if (l != "side")
      return sendError(res, 400, "bad-message", "must be one of: side, heat, wipe", "/layout");
  }
  double wipe = 0.5;
  if (req.has_param("wipe")) {
    auto w = numberList(req.get_param_value("wipe"), 1, 1);
    if (!w || !((*w)[0] >= 0 && (*w)[0] <= 1))
      return sendError(res, 400, "bad-message", "must be a number from 0 to 1", "/wipe");
    wipe = (*w)[0];
  }
  const std::optional<ImageFormat> f = formatParam(req, res, false);
  if (!f) return;
  const renderer::RenderRequest request = renderRequestFor(*view, kind);
  StillSlot slot(ctx.stills, tokenOf(req));
  if (!slot) return sendStillsBusy(res);
  Result<renderer::PictureDifference> compared =
      ctx.render
          .submitStill(
              [a = docs[0], b = docs[1], request](renderer::Renderer& r) {
                return renderer::comparePictures(r, *a, *b, request);
              },
              tokenOf(req))
          .get();
  if (!compared) return sendProblems(res, 500, "render", compared.problems());
  const auto type = f->type;
  Result<std::vector<std::uint8_t>> encoded =
      submit(ctx.stillEncoder, [&]() {
        return renderer::encodeImage(type, renderer::compareImage(compared.value(), layout, wipe));
      }).get();
  if (!encoded) return sendProblems(res, 500, "render", encoded.problems());
  char number[32];
  res.set_header("X-Glint-Versions",
                 std::to_string(versions[0]) + "," + std::to_string(versions[1]));
  std::snprintf(number, sizeof number, "%.6f", compared->maxDifference);
  res.set_header("X-Glint-Diff-Max", number);
  std::snprintf(number, sizeof number, "%.6f", compared->meanDifference);
  res.set_header("X-Glint-Diff-Mean", number);
  res.set_header("X-Glint-Diff-Changed", std::to_string(compared->changedPixels));
  res.set_content(std::string(encoded->begin(), encoded->end()), f->mime);
}

const std::vector<Route>& routes();

/// The GET routes a job may stand for: the review renders and stills.
bool jobRoute(const Route& r) {
  static const std::set<std::string> kJobPaths = {
      "/api/docs/{id}/render", "/api/docs/{id}/turntable", "/api/docs/{id}/contact-sheet",
      "/api/docs/{id}/compare"};
  return std::string(r.method) == "get" && kJobPaths.count(r.path) > 0;
}

/// The request a job's target stands for, as httplib would have parsed it, and its route; null
/// when no job route matches the path.
const Route* jobRequest(const std::string& target, const std::string& token, Request& out) {
  const std::size_t q = target.find('?');
  out.method = "GET";
  out.target = target;
  out.path = target.substr(0, q);
  if (q != std::string::npos) httplib::detail::parse_query_text(target.substr(q + 1), out.params);
  out.headers.emplace("Authorization", "Bearer " + token);
  for (const Route& r : routes())
    if (jobRoute(r) && std::regex_match(out.path, out.matches, std::regex(r.pattern))) return &r;
  return nullptr;
}

std::int64_t wallMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

json jobJson(const RenderJob& job) {
  json out = {{"id", job.id},
              {"status", jobStateName(job.state)},
              {"get", job.target},
              {"created_ms", job.createdMs}};
  if (job.state == RenderJob::State::Done || job.state == RenderJob::State::Failed) {
    out["http_status"] = job.httpStatus;
    out["finished_ms"] = job.finishedMs;
  }
  if (job.state == RenderJob::State::Done) out["result"] = "/api/jobs/" + job.id + "/result";
  if (job.state == RenderJob::State::Failed && job.body) {
    Result<json> error = protocol::parseJson(*job.body);
    if (error && error.value().contains("error")) out["error"] = error.value()["error"];
  }
  return out;
}

/// POST /api/jobs {"get": "/api/docs/{id}/turntable?..."}: 202 and the job; its token is the
/// one of the GET (checked now, and the one that may read the job).
void submitJob(Context& ctx, const Request& req, Response& res) {
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"get"}, res)) return;
  if (!body->contains("get") || !(*body)["get"].is_string())
    return sendError(res, 400, "bad-message", "is required: the path and query of a GET", "/get");
  const std::string target = (*body)["get"].get<std::string>();
  const std::string token = tokenOf(req);
  Request run;
  const Route* route = jobRequest(target, token, run);
  if (!route)
    return sendError(res, 400, "bad-message",
                     "must be the path of a render, turntable, contact-sheet or compare GET",
                     "/get");
  if (!onlyQuery(*route, run, res)) return;
  if (!openFor(ctx, run, res, Role::View)) return;  // no token, a wrong one, no document
  std::optional<RenderJob> job = ctx.jobs.add(randomToken(), target, token, wallMs());
  if (!job) {
    res.set_header("Retry-After", "5");
    return sendError(res, 429, "rate-limited",
                     "this token already has " +
                         std::to_string(RenderJobs::kMaxUnfinishedPerToken) +
                         " jobs queued or running");
  }
  ctx.jobRunner.post([&ctx, id = job->id, target, token] {
    ctx.jobs.start(id);
    Request run;
    Response answer;
    const Route* route = jobRequest(target, token, run);
    try {
      if (ctx.stopping)
        sendError(answer, 503, "busy", "the server stopped before the job ran; submit it again");
      else if (route && onlyQuery(*route, run, answer))
        route->handler(ctx, run, answer);
    } catch (const std::exception& e) {
      answer = Response();
      sendError(answer, 500, "internal", std::string("the job failed: ") + e.what());
    }
    std::map<std::string, std::string> headers;
    for (const auto& [name, value] : answer.headers)
      if (name.rfind("X-Glint-", 0) == 0 || name == "Retry-After") headers[name] = value;
    const int status = answer.status <= 0 ? 200 : answer.status;
    ctx.jobs.finish(id, status, answer.get_header_value("Content-Type"), std::move(headers),
                    std::make_shared<const std::string>(std::move(answer.body)), wallMs());
    // The document's clients that joined with the submitting token hear it at once (a job is
    // told to nobody else); a document nobody has open is not loaded for it.
    if (route && run.matches.size() > 1)
      if (std::shared_ptr<Session> live = ctx.hub.liveSession(run.matches[1].str()))
        live->postJobFinished(live->grantFor(token, ctx.hub.ownerToken()),
                              {id, status >= 200 && status < 300 ? "done" : "failed", status});
  });
  res.status = 202;
  res.set_header("Location", "/api/jobs/" + job->id);
  res.set_content(jobJson(*job).dump(), "application/json");
}

/// The job of the route's first capture, for the token that submitted it (404 for any other, so
/// a job's existence is not told to anyone else).
std::optional<RenderJob> jobFor(Context& ctx, const Request& req, Response& res) {
  std::optional<RenderJob> job = ctx.jobs.find(req.matches[1]);
  if (!job || job->token != tokenOf(req)) {
    sendError(res, 404, kNotFound, "no such job for this token", "/id");
    return std::nullopt;
  }
  return job;
}

void getJob(Context& ctx, const Request& req, Response& res) {
  if (std::optional<RenderJob> job = jobFor(ctx, req, res)) sendJson(res, 200, jobJson(*job));
}

void getJobResult(Context& ctx, const Request& req, Response& res) {
  std::optional<RenderJob> job = jobFor(ctx, req, res);
  if (!job) return;
  if (job->state == RenderJob::State::Queued || job->state == RenderJob::State::Running) {
    res.set_header("Retry-After", "1");
    return sendError(res, 409, "not-ready", std::string("the job is ") + jobStateName(job->state));
  }
  res.status = job->httpStatus;
  for (const auto& [name, value] : job->headers) res.set_header(name.c_str(), value);
  res.set_content(job->body ? *job->body : std::string(), job->contentType.c_str());
}

void pickPoint(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"x", "y", "width", "height", "camera", "light"}, res)) return;
  // The body is a view message without "views" plus the pixel: decode it as one.
  json asView = {{"type", "view"}, {"views", {"model"}}};
  for (const char* k : {"width", "height", "camera", "light"})
    if (body->contains(k)) asView[k] = (*body)[k];
  auto decoded = protocol::decodeClientMessage(asView);
  if (auto* error = std::get_if<protocol::MessageError>(&decoded))
    return sendProblems(res, 400, "bad-message", error->problems);
  const auto view = std::get<protocol::ViewMessage>(std::get<protocol::ClientMessage>(decoded));
  int xy[2] = {0, 0};
  const char* names[2] = {"x", "y"};
  const int sides[2] = {view.width, view.height};
  for (int i = 0; i < 2; ++i) {
    if (!body->contains(names[i]))
      return sendError(res, 400, "bad-message", "is required", std::string("/") + names[i]);
    const json& v = (*body)[names[i]];
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() >= sides[i])
      return sendError(res, 400, "bad-message",
                       "must be an integer pixel between 0 and " + std::to_string(sides[i] - 1),
                       std::string("/") + names[i]);
    xy[i] = v.get<int>();
  }
  std::shared_ptr<const Document> doc = session->snapshot();
  StillSlot slot(ctx.stills, tokenOf(req));
  if (!slot) return sendStillsBusy(res);
  const protocol::PickResultMessage picked =
      ctx.render
          .submitStill([doc, view, x = xy[0],
                        y = xy[1]](renderer::Renderer& r) { return pickAt(r, *doc, view, x, y); },
                       tokenOf(req))
          .get();
  // The WebSocket's pick answer without its envelope (type and seq).
  json result = json::parse(protocol::encodeServerMessage(picked));
  result.erase("type");
  result.erase("seq");
  sendJson(res, 200, result);
}

void uploadLayer(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition || !preconditionHoldsNow(*session, *precondition, res)) return;
  int config = -1;
  const std::string c = req.matches[2];
  if (std::from_chars(c.data(), c.data() + c.size(), config).ec != std::errc() || config < 0 ||
      config >= static_cast<int>(session->snapshot()->highlight.configs.size()))
    return sendError(res, 404, "not-found", "no configuration " + c, "/config");
  const std::string layerName = req.matches[3];
  if (layerName != "color" && layerName != "intensity")
    return sendError(res, 404, "not-found", "layers are color and intensity", "/layer");
  if (req.body.empty())
    return sendError(res, 400, "bad-message", "send the image file as the body");
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(req.body.data()),
                                            req.body.size());
  ImportSlot slot(ctx.imports);
  if (!slot) return sendBusy(res);
  const int side = ctx.hub.limits().maxImageSide;
  const renderer::ReadLimits limits{side, side, static_cast<std::int64_t>(side) * side, 16};
  // The op carries the layer's size, not the file's: a 2048x2048 image into a 128x128 layer is
  // 128x128 in the op, the log and every broadcast.
  const int layerSide = session->snapshot()->highlight.layerSize;
  const LayerKind kind = layerName == "color" ? LayerKind::Color : LayerKind::Intensity;
  struct Decoded {
    int width = 0, height = 0;  ///< the file's
    int status = 200;
    std::vector<Problem> problems;
    std::optional<SetLayerOp> op;
  };
  // The decode and the keeping of the file as sent run side by side (a 4000 x 4000 PNG: about
  // 0.5 s and 0.15 s); a file that turns out unreadable is deleted again.
  std::future<Decoded> decoding = submit(ctx.importDecoder, [&]() {
    Decoded d;
    Result<renderer::ImageAtSize> sized = renderer::readImageFromMemoryAt(
        bytes, layerSide, layerSide, limits, ForegroundGate::yielder(ctx.options.foreground));
    if (!sized) return Decoded{0, 0, 415, sized.problems(), std::nullopt};
    d.width = sized->fileWidth;
    d.height = sized->fileHeight;
    Result<SetLayerOp> op = layerFromImage(sized->image, config, kind);
    if (!op) return Decoded{0, 0, 400, op.problems(), std::nullopt};
    d.op = std::move(op.value());
    return d;
  });
  // Meanwhile the file as sent goes to the store, a part at a time, also in the background.
  std::future<Result<std::int64_t>> keeping = submit(ctx.importStore, [&] {
    const std::optional<renderer::ImageFileType> type = renderer::sniffImageFileType(bytes);
    return ctx.hub.store().putImage(session->id(), layerName,
                                    type ? std::string(renderer::imageFileTypeName(*type)) : "",
                                    bytes, ForegroundGate::yielder(ctx.options.foreground));
  });
  Result<std::int64_t> imageId = keeping.get();
  Decoded decoded = decoding.get();
  if (!decoded.op) {
    if (imageId) (void)ctx.hub.store().deleteImage(imageId.value());
    return sendProblems(res, decoded.status, "bad-image", decoded.problems);
  }
  if (!imageId) return sendProblems(res, 500, "storage", imageId.problems());
  Session::BatchOutcome out =
      session->applyBatch(restAuthor(req, ""), {Op(std::move(*decoded.op))}, *precondition);
  if (!out.ok) {
    (void)ctx.hub.store().deleteImage(imageId.value());
    return sendRefusal(res, *session, out.code, out.problems);
  }
  setVersionTag(res, out.versions.back());
  sendJson(res, 200,
           {{"version", out.versions.back()},
            {"image", imageId.value()},
            {"width", decoded.width},
            {"height", decoded.height}});
}

void uploadMesh(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::Edit);
  if (!session) return;
  const std::optional<VersionPrecondition> precondition = ifMatchOf(req, res);
  if (!precondition || !preconditionHoldsNow(*session, *precondition, res)) return;
  if (req.body.empty()) return sendError(res, 400, "bad-message", "send the OBJ file as the body");
  ImportSlot slot(ctx.imports);
  if (!slot) return sendBusy(res);
  // Parsed here (GL-free, on this worker); only the upload to the GPU runs on the render thread.
  const Limits& limits = ctx.hub.limits();
  Result<renderer::Mesh> mesh = renderer::parseObj(
      req.body, "upload", renderer::ObjLimits{limits.maxObjTriangles, limits.maxObjVertices});
  if (!mesh) return sendProblems(res, 415, "bad-mesh", mesh.problems());
  Result<std::int64_t> id = ctx.hub.store().putImage(
      session->id(), "mesh", "obj",
      {reinterpret_cast<const std::uint8_t*>(req.body.data()), req.body.size()});
  if (!id) return sendProblems(res, 500, "storage", id.problems());
  const std::string name = "obj-" + std::to_string(id.value());
  Result<bool> added =
      ctx.render
          .submit([&mesh, name](renderer::Renderer& r) { return r.addMesh(name, mesh.value()); })
          .get();
  if (!added) return sendProblems(res, 500, "render", added.problems());
  ctx.hub.registerMesh(name, session->id());
  Session::BatchOutcome out =
      session->applyBatch(restAuthor(req, ""), {Op(SetMeshOp{name})}, *precondition);
  if (!out.ok) return sendRefusal(res, *session, out.code, out.problems);
  setVersionTag(res, out.versions.back());
  json warnings = mesh->warnings;
  sendJson(res, 200,
           {{"mesh", name},
            {"version", out.versions.back()},
            {"triangles", mesh->indices.size() / 3},
            {"warnings", std::move(warnings)}});
}

void exportBundle(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  std::shared_ptr<const Document> doc = documentFromQuery(ctx, req, res, *session, "version");
  if (!doc) return;
  Result<json> bundle = documentBundle(*doc);
  if (!bundle) return sendProblems(res, 500, "export", bundle.problems());
  // The document's comments, whichever version is exported (docs/export.md).
  json comments = json::array();
  for (const StoredComment& c : ctx.hub.store().comments(session->id()))
    comments.push_back(protocol::encodeComment(commentOf(c)));
  bundle.value()["comments"] = std::move(comments);
  res.set_header("Content-Disposition",
                 "attachment; filename=\"" + session->id() + ".glint.json\"");
  res.set_header("X-Glint-Version", std::to_string(doc->version));
  sendJson(res, 200, bundle.value());
}

void exportShader(Context& ctx, const Request& req, Response& res) {
  auto session = openFor(ctx, req, res, Role::View);
  if (!session) return;
  std::shared_ptr<const Document> doc = documentFromQuery(ctx, req, res, *session, "version");
  if (!doc) return;
  Result<json> shader = standaloneShader(*doc);
  if (!shader) return sendProblems(res, 500, "export", shader.problems());
  res.set_header("X-Glint-Version", std::to_string(doc->version));
  sendJson(res, 200, shader.value());
}

void fitStroke(Context& ctx, const Request& req, Response& res) {
  std::optional<json> body = bodyJson(req, res, ctx.hub.limits());
  if (!body || !onlyFields(*body, {"points", "controls", "closed"}, res)) return;
  if (!body->contains("points"))
    return sendError(res, 400, "bad-message", "is required", "/points");
  Result<std::vector<Vec2>> stroke = protocol::decodeStroke((*body)["points"]);
  if (!stroke) return sendProblems(res, 400, "bad-message", prefixed(stroke.problems(), "/points"));
  if (const std::size_t most = ctx.hub.limits().maxStrokePoints; stroke->size() > most)
    return sendError(res, 400, "bad-message",
                     "must hold at most " + std::to_string(most) + " points, not " +
                         std::to_string(stroke->size()),
                     "/points");
  FitOptions options;
  if (body->contains("controls")) {
    const json& c = (*body)["controls"];
    if (!c.is_number_integer() || c.get<long long>() < kMinControlPoints ||
        c.get<long long>() > kMaxControlPoints)
      return sendError(res, 400, "bad-message",
                       "must be an integer between " + std::to_string(kMinControlPoints) + " and " +
                           std::to_string(kMaxControlPoints),
                       "/controls");
    options.controlPoints = c.get<int>();
  }
  if (body->contains("closed")) {
    if (!(*body)["closed"].is_boolean())
      return sendError(res, 400, "bad-message", "must be true or false", "/closed");
    options.closed = (*body)["closed"].get<bool>();
  }
  Result<FitResult> fit = fitCurve(stroke.value(), options);
  // The fit's pointers name the body's own fields (/points/5, /controls).
  if (!fit) return sendProblems(res, 400, "invalid-stroke", fit.problems());
  sendJson(res, 200,
           {{"curve", protocol::encodeCurve(fit->curve)},
            {"report", protocol::encodeFitReport(fit->report)}});
}

const std::vector<Route>& routes() {
  static const std::vector<Route> table{
      {"get", "/api/config", R"(/api/config)", getConfig},
      {"get", "/api/openapi.json", R"(/api/openapi\.json)", getOpenApi},
      {"get", "/api/examples", R"(/api/examples)", getExamples},
      {"get", "/api/docs", R"(/api/docs)", listDocs},
      {"post", "/api/docs", R"(/api/docs)", createDoc},
      {"get", "/api/docs/{id}", R"(/api/docs/([A-Za-z0-9_-]+))", getDoc},
      {"put", "/api/docs/{id}", R"(/api/docs/([A-Za-z0-9_-]+))", replaceDoc},
      {"delete", "/api/docs/{id}", R"(/api/docs/([A-Za-z0-9_-]+))", deleteDoc},
      {"post", "/api/docs/{id}/rename", R"(/api/docs/([A-Za-z0-9_-]+)/rename)", renameDoc},
      {"post", "/api/docs/{id}/duplicate", R"(/api/docs/([A-Za-z0-9_-]+)/duplicate)", duplicateDoc},
      {"post", "/api/docs/{id}/tokens/{kind}", R"(/api/docs/([A-Za-z0-9_-]+)/tokens/([a-z]+))",
       rotateToken},
      {"get", "/api/docs/{id}/webhooks", R"(/api/docs/([A-Za-z0-9_-]+)/webhooks)", listWebhooks},
      {"post", "/api/docs/{id}/webhooks", R"(/api/docs/([A-Za-z0-9_-]+)/webhooks)", createWebhook},
      {"delete", "/api/docs/{id}/webhooks/{webhook}",
       R"(/api/docs/([A-Za-z0-9_-]+)/webhooks/([0-9]{1,18}))", deleteWebhook},
      {"post", "/api/docs/{id}/ops", R"(/api/docs/([A-Za-z0-9_-]+)/ops)", postOps},
      {"get",
       "/api/docs/{id}/ops",
       R"(/api/docs/([A-Za-z0-9_-]+)/ops)",
       listOps,
       {"since", "limit"}},
      {"get", "/api/docs/{id}/versions/{version}",
       R"(/api/docs/([A-Za-z0-9_-]+)/versions/([0-9]+))", docAtVersion},
      {"post", "/api/docs/{id}/versions/{version}/restore",
       R"(/api/docs/([A-Za-z0-9_-]+)/versions/([0-9]+)/restore)", restoreVersion},
      {"get", "/api/docs/{id}/named-versions", R"(/api/docs/([A-Za-z0-9_-]+)/named-versions)",
       listNamedVersions},
      {"post", "/api/docs/{id}/named-versions", R"(/api/docs/([A-Za-z0-9_-]+)/named-versions)",
       createNamedVersion},
      // A name may hold any character but a control one, "/" included (sent as %2F).
      {"delete", "/api/docs/{id}/named-versions/{name}",
       R"(/api/docs/([A-Za-z0-9_-]+)/named-versions/(.+))", deleteNamedVersion},
      {"get",
       "/api/docs/{id}/comments",
       R"(/api/docs/([A-Za-z0-9_-]+)/comments)",
       listComments,
       {"state"}},
      {"post", "/api/docs/{id}/comments", R"(/api/docs/([A-Za-z0-9_-]+)/comments)", createComment},
      {"post", "/api/docs/{id}/comments/{comment}/replies",
       R"(/api/docs/([A-Za-z0-9_-]+)/comments/([^/]+)/replies)", replyToComment},
      {"post", "/api/docs/{id}/comments/{comment}/resolve",
       R"(/api/docs/([A-Za-z0-9_-]+)/comments/([^/]+)/resolve)", resolveComment},
      {"delete", "/api/docs/{id}/comments/{comment}",
       R"(/api/docs/([A-Za-z0-9_-]+)/comments/([^/]+))", deleteComment},
      {"get",
       "/api/docs/{id}/render",
       R"(/api/docs/([A-Za-z0-9_-]+)/render)",
       renderStill,
       {"light", "camera", "size", "view", "format", "version"}},
      {"get",
       "/api/docs/{id}/turntable",
       R"(/api/docs/([A-Za-z0-9_-]+)/turntable)",
       turntable,
       {"orbit", "frames", "size", "frame_ms", "quality", "version"}},
      {"get",
       "/api/docs/{id}/compare",
       R"(/api/docs/([A-Za-z0-9_-]+)/compare)",
       compareVersions,
       {"a", "b", "b_doc", "b_token", "light", "camera", "size", "view", "layout", "wipe",
        "format"}},
      {"get",
       "/api/docs/{id}/contact-sheet",
       R"(/api/docs/([A-Za-z0-9_-]+)/contact-sheet)",
       contactSheet,
       {"lights", "views", "size", "format", "version"}},
      {"post", "/api/docs/{id}/pick", R"(/api/docs/([A-Za-z0-9_-]+)/pick)", pickPoint},
      {"post", "/api/docs/{id}/layers/{config}/{layer}",
       R"(/api/docs/([A-Za-z0-9_-]+)/layers/([0-9]+)/([a-z]+))", uploadLayer},
      {"post", "/api/docs/{id}/mesh", R"(/api/docs/([A-Za-z0-9_-]+)/mesh)", uploadMesh},
      {"get",
       "/api/docs/{id}/export",
       R"(/api/docs/([A-Za-z0-9_-]+)/export)",
       exportBundle,
       {"version"}},
      {"get",
       "/api/docs/{id}/shader",
       R"(/api/docs/([A-Za-z0-9_-]+)/shader)",
       exportShader,
       {"version"}},
      {"post", "/api/fit", R"(/api/fit)", fitStroke},
      {"post", "/api/jobs", R"(/api/jobs)", submitJob},
      {"get", "/api/jobs/{id}", R"(/api/jobs/([A-Za-z0-9_-]{32}))", getJob},
      {"get", "/api/jobs/{id}/result", R"(/api/jobs/([A-Za-z0-9_-]{32})/result)", getJobResult},
  };
  return table;
}

}  // namespace

std::vector<RouteInfo> restRoutes() {
  std::vector<RouteInfo> out;
  for (const Route& r : routes()) {
    RouteInfo info{r.method, r.path, {"token"}};
    info.query.insert(info.query.end(), r.query.begin(), r.query.end());
    out.push_back(std::move(info));
  }
  return out;
}

struct RestServer::Impl {
  Context ctx;
  HttpServer server;
  std::thread thread;
  int port = 0;
};

RestServer::RestServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RestServer::~RestServer() {
  stop();
}

Result<std::unique_ptr<RestServer>> RestServer::start(Hub& hub, renderer::RenderThread& render,
                                                      RestServerOptions options) {
  auto impl = std::unique_ptr<Impl>(new Impl{Context{hub, render, options}, {}, {}, 0});
  httplib::Server& s = impl->server;
  const std::size_t maxBody = hub.limits().maxRestBodyBytes;
  const int threads = std::max(4, options.threads);
  s.new_task_queue = [threads] {
    return new httplib::ThreadPool(static_cast<std::size_t>(threads));
  };
  s.set_tcp_nodelay(true);
  s.set_read_timeout(options.readTimeoutSeconds, 0);
  s.set_write_timeout(options.writeTimeoutSeconds, 0);
  // One request per connection (the answer says Connection: close). httplib 0.11.4 keeps a
  // connection only by the request's headers: a body refused from its Content-Length would stay
  // unread in the socket and be parsed as the next request line (an unbounded line: the 30 MB
  // body became 60 MB of server memory). Closing after each answer leaves it unread, and an
  // idle kept-alive connection can no longer hold one of the workers.
  s.set_keep_alive_timeout(5);
  s.set_keep_alive_max_count(1);
  s.set_payload_max_length(maxBody);
  const Limits limits = hub.limits();
  s.set_pre_routing_handler([limits](const Request& req, Response& res) {
    // Every answer says Connection: close already (one request per connection).
    auto refuse = [&](int status, const std::string& code, const std::string& message) {
      sendError(res, status, code, message);
      return httplib::Server::HandlerResponse::Handled;
    };
    // httplib has read the header block by now (nginx bounds it in front, docs/deploy.md); no
    // handler runs for one past these limits.
    std::size_t headerBytes = 0;
    for (const auto& [name, value] : req.headers) headerBytes += name.size() + value.size() + 4;
    if (req.headers.size() > kMaxHeaderCount || headerBytes > kMaxHeaderBytes)
      return refuse(431, "too-large",
                    "at most " + std::to_string(kMaxHeaderCount) + " header lines and " +
                        std::to_string(kMaxHeaderBytes) + " bytes of headers");
    // A path whose percent-decoding holds a control character (%00, %0A, ...) names no file
    // and no route: the static file server would cut it at the NUL and serve index.html with
    // the type of what followed ("/index.html%00.png" as image/png).
    if (std::any_of(req.path.begin(), req.path.end(),
                    [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }))
      return refuse(400, "bad-request", "the path holds a control character");
    if (req.has_header("Transfer-Encoding"))
      return refuse(400, "bad-request",
                    "Transfer-Encoding is not accepted: send the body with one Content-Length");
    const std::size_t lengths = req.get_header_value_count("Content-Length");
    if (lengths > 1) return refuse(400, "bad-request", "more than one Content-Length");
    if (lengths == 1) {
      const std::string v = req.get_header_value("Content-Length");
      std::uint64_t n = 0;
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
      if (ec != std::errc() || end != v.data() + v.size())
        return refuse(400, "bad-request", "Content-Length must be a number");
      if (const std::size_t most = bodyLimitFor(req.method, req.path, limits); n > most)
        return refuse(413, "too-large",
                      "this route takes a body of at most " + std::to_string(most) + " bytes");
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  s.set_exception_handler([](const Request&, Response& res, std::exception_ptr e) {
    try {
      if (e) std::rethrow_exception(e);
    } catch (...) {
      logUnexpected("a REST handler");
    }
    // The library's words stay in the log: they may quote the request, or name our internals.
    sendError(res, 500, "internal", kInternalErrorMessage);
  });
  s.set_error_handler([](const Request&, Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404)
      sendError(res, 404, "not-found", "no such route");
    else if (res.status == 413)
      sendError(res, 413, "too-large", "the body is too large");
    else if (res.status == 405)
      sendError(res, 405, "method-not-allowed", "not for this route");
    else
      sendError(res, res.status, "http", "HTTP error " + std::to_string(res.status));
  });
  Context* ctx = &impl->ctx;
  for (const Route& r : routes()) {
    auto handler = [ctx, &r](const Request& req, Response& res) {
      if (onlyQuery(r, req, res)) r.handler(*ctx, req, res);
    };
    const std::string method = r.method;
    if (method == "get")
      s.Get(r.pattern, handler);
    else if (method == "post")
      s.Post(r.pattern, handler);
    else if (method == "put")
      s.Put(r.pattern, handler);
    else if (method == "delete")
      s.Delete(r.pattern, handler);
  }
  if (!options.webDir.empty() && !s.set_mount_point("/", options.webDir))
    return Problem{"/web", "cannot serve static files from " + options.webDir};
  if (options.port == 0) {
    impl->port = s.bind_to_any_port(options.host);
  } else {
    impl->port = s.bind_to_port(options.host, options.port) ? options.port : -1;
  }
  if (impl->port <= 0)
    return Problem{"/port",
                   "cannot listen on " + options.host + ":" + std::to_string(options.port)};
  impl->thread = std::thread([server = &impl->server] { server->listen_after_bind(); });
  return std::unique_ptr<RestServer>(new RestServer(std::move(impl)));
}

int RestServer::port() const {
  return impl_->port;
}

void RestServer::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->server.stop();
  impl_->thread.join();
  // The jobs use the hub and the render thread, which the caller stops next.
  impl_->ctx.stopping = true;
  impl_->ctx.jobRunner.stop();
}

}  // namespace glint::server
