// One WebSocket connection on Boost.Beast, and what connections share: the lobby of those that
// have not said hello, the budgets. Private to the server (ws_server.cpp) and its tests, which
// run a Connection over Beast's test::stream (ws_connection_test.cpp); Beast's headers stay out
// of every public header.
//
// Each connection lives on its own strand: reads, writes and its queues are touched only there,
// and other threads reach it by posting (ClientSink). One write is in flight per connection; text
// messages queue in order (bounded: a client that stops reading is closed), frames wait in one
// slot per view, where a newer frame replaces an older one.
#pragma once

#include <linux/sockios.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <chrono>
#include <deque>
#include <list>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <thread>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "glint/core/blend.h"
#include "glint/core/validate.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"
#include "glint/server/frame_service.h"
#include "glint/server/session.h"
#include "glint/server/tokens.h"
#include "glint/server/ws_server.h"
#include "unexpected.h"

namespace glint::server::ws {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// Text a client has not read yet, past which it is closed as too slow (its frames never
/// queue: they replace each other). One whole-layer op on a 1024^2 colour layer, with its
/// effect, is about 34 MB of JSON.
constexpr std::size_t kMaxQueuedTextBytes = 64u << 20;
/// While all connections together queue more than WsServerOptions::maxQueuedBytes, a client
/// holding more than this is closed as too slow (the others go on).
constexpr std::size_t kFairQueuedTextBytes = 4u << 20;
/// How long a too-slow client's last write may take before its connection is cut without a
/// close frame.
constexpr auto kSlowCloseTimeout = std::chrono::seconds(10);
/// Frames of a message: at most kMaxFrameBytes, and none smaller than kMinFrameBytes unless it
/// ends the message; room kept in the send buffer for a close frame; how often a writer waiting
/// for room looks again; the send buffer asked for (Linux caps it at net.core.wmem_max).
constexpr std::size_t kMaxFrameBytes = 256u << 10;
constexpr std::size_t kMinFrameBytes = 4u << 10;
constexpr std::size_t kCloseReserve = 1u << 10;
constexpr auto kSendPoll = std::chrono::milliseconds(5);
constexpr int kSendBufferBytes = 4 << 20;
constexpr auto kHelloTimeout = std::chrono::seconds(10);
constexpr auto kPresenceInterval = std::chrono::milliseconds(50);  // at most 20 per second
/// Messages of any kind per second per connection (with a burst as large), past which the
/// connection reads more slowly: nothing is dropped.
constexpr double kMessagesPerSecond = 1000;

/// A token bucket: `rate` per second, at most `burst` at once.
class RateLimit {
 public:
  RateLimit(double rate, double burst) : rate_(rate), burst_(burst), tokens_(burst) {}
  bool take() {
    refill();
    if (tokens_ < 1) return false;
    tokens_ -= 1;
    return true;
  }
  /// Takes one even when there is none (going into debt); returns the seconds until the debt
  /// is paid, 0 when there was a token.
  double takeDebt() {
    refill();
    tokens_ -= 1;
    return tokens_ >= 0 ? 0 : -tokens_ / rate_;
  }

 private:
  void refill() {
    const Clock::time_point now = Clock::now();
    tokens_ =
        std::min(burst_, tokens_ + rate_ * std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }

  double rate_, burst_, tokens_;
  Clock::time_point last_ = Clock::now();
};

/// An op, undo, redo or restore message (answered by ack or reject, never by a bare error), or
/// a comment, reply or resolve (answered by a broadcast or a reject).
inline bool isEdit(const json& message) {
  if (!message.is_object() || !message.contains("type") || !message["type"].is_string())
    return false;
  const std::string& type = message["type"].get_ref<const std::string&>();
  return type == "op" || type == "undo" || type == "redo" || type == "restore" ||
         type == "comment" || type == "reply" || type == "resolve" || type == "delete-comment";
}

/// A connection as the lobby sees it: one that may be asked to leave.
class LobbyMember {
 public:
  virtual ~LobbyMember() = default;
  /// Out of the lobby to make room for a newcomer (any thread).
  virtual void evict() = 0;
};

/// Connections that have not said hello yet (the TCP connection, the upgrade, the wait for
/// hello), oldest first. Bounded per address and in all: a newcomer past either bound evicts the
/// oldest waiting connection of its address (or of all), so idle handshakes cannot lock anyone
/// out, and a client that says hello at once always gets in.
class Lobby {
 public:
  Lobby(int maxWaiting, int maxPerAddress) : max_(maxWaiting), maxPerAddress_(maxPerAddress) {}

  /// Adds a connection under a new ticket; returns it and, when a bound was passed, the
  /// connection to evict (already out of the lobby).
  std::pair<std::uint64_t, std::shared_ptr<LobbyMember>> enter(std::weak_ptr<LobbyMember> c,
                                                               const std::string& address) {
    std::lock_guard lock(mutex_);
    const std::uint64_t ticket = next_++;
    waiting_[ticket] = {std::move(c), address};
    const bool overAddress = ++perAddress_[address] > maxPerAddress_;
    std::shared_ptr<LobbyMember> evicted;
    if (overAddress || static_cast<int>(waiting_.size()) > max_) {
      // Tickets grow with time: the map's first entries are the oldest.
      for (auto it = waiting_.begin(); it != waiting_.end() && it->first != ticket; ++it) {
        if (overAddress && it->second.address != address) continue;
        evicted = it->second.connection.lock();
        eraseLocked(it);
        break;
      }
    }
    return {ticket, std::move(evicted)};
  }

  /// The connection said hello or closed (a ticket already evicted is ignored).
  void leave(std::uint64_t ticket) {
    std::lock_guard lock(mutex_);
    if (auto it = waiting_.find(ticket); it != waiting_.end()) eraseLocked(it);
  }

  int size() const {
    std::lock_guard lock(mutex_);
    return static_cast<int>(waiting_.size());
  }

 private:
  struct Waiting {
    std::weak_ptr<LobbyMember> connection;
    std::string address;
  };
  void eraseLocked(std::map<std::uint64_t, Waiting>::iterator it) {
    if (--perAddress_[it->second.address] == 0) perAddress_.erase(it->second.address);
    waiting_.erase(it);
  }

  mutable std::mutex mutex_;
  std::map<std::uint64_t, Waiting> waiting_;
  std::map<std::string, int> perAddress_;
  std::uint64_t next_ = 1;
  const int max_, maxPerAddress_;
};

struct Shared {
  Hub& hub;
  FrameService& frames;
  WsServerOptions options;
  Lobby lobby{options.maxWaitingForHello, options.maxWaitingPerAddress};
  std::atomic<int> joined{0};  ///< connections past hello
  /// Text queued for every connection together (WsServerOptions::maxQueuedBytes).
  std::atomic<std::size_t> queuedBytes{0};
};

/// What a connection needs of its transport beyond Beast's stream concept: the peer's address,
/// the HTTP read deadline, cutting it, and how full its send buffer is. Specialised for TCP here;
/// tests specialise it for Beast's test::stream (ws_connection_test.cpp).
template <typename Stream>
struct Transport;

template <>
struct Transport<beast::tcp_stream> {
  static std::string peerAddress(beast::tcp_stream& s) {
    beast::error_code ec;
    const tcp::endpoint peer = s.socket().remote_endpoint(ec);
    return ec ? std::string("?") : peer.address().to_string();
  }
  static void expiresAfter(beast::tcp_stream& s, std::chrono::seconds timeout) {
    s.expires_after(timeout);
  }
  static void expiresNever(beast::tcp_stream& s) { s.expires_never(); }
  /// Shuts the connection down at once (the peer sees it end).
  static void cut(beast::tcp_stream& s) {
    beast::error_code ignored;
    s.socket().shutdown(tcp::socket::shutdown_both, ignored);
    s.socket().close(ignored);
  }
  static void shutdown(beast::tcp_stream& s) {
    beast::error_code ignored;
    s.socket().shutdown(tcp::socket::shutdown_both, ignored);
  }
  /// Bytes the kernel holds for this socket that the peer has not acknowledged (SIOCOUTQ).
  static std::size_t unsentBytes(beast::tcp_stream& s) {
    int unsent = 0;
    ::ioctl(s.socket().native_handle(), SIOCOUTQ, &unsent);
    return unsent > 0 ? static_cast<std::size_t>(unsent) : 0;
  }
  /// Payload bytes the socket's send buffer takes (Linux reports twice that for bookkeeping).
  static std::size_t sendBufferBytes(beast::tcp_stream& s) {
    net::socket_base::send_buffer_size size;
    beast::error_code ignored;
    s.socket().get_option(size, ignored);
    return static_cast<std::size_t>(std::max(0, size.value())) / 2;
  }
};

/// One WebSocket client: its handshake, its hello, its messages to the document's actor, and its
/// writes. `Stream` is beast::tcp_stream in the server, Beast's test::stream in tests.
template <typename Stream>
class Connection : public ClientSink,
                   public LobbyMember,
                   public std::enable_shared_from_this<Connection<Stream>> {
  using Net = Transport<Stream>;

 public:
  template <typename Socket>
  Connection(Socket&& socket, Shared& shared)
      : ws_(std::forward<Socket>(socket)),
        shared_(shared),
        helloTimer_(ws_.get_executor()),
        presenceTimer_(ws_.get_executor()),
        readTimer_(ws_.get_executor()),
        slowTimer_(ws_.get_executor()),
        opLimit_(shared.hub.limits().opsPerSecond, shared.hub.limits().opsBurst),
        messageLimit_(kMessagesPerSecond, kMessagesPerSecond),
        sendTimer_(ws_.get_executor()) {}
  ~Connection() override { releaseBudgets(); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void start() {
    net::dispatch(ws_.get_executor(), [self = this->shared_from_this()] {
      auto [ticket, evicted] =
          self->shared_.lobby.enter(self, Net::peerAddress(beast::get_lowest_layer(self->ws_)));
      self->ticket_ = ticket;
      if (evicted) evicted->evict();
      self->readHandshake();
    });
  }

  void evict() override {
    net::post(ws_.get_executor(), [self = this->shared_from_this()] {
      if (self->closed_ || self->session_) return;
      if (!self->upgraded_) {
        Net::cut(beast::get_lowest_layer(self->ws_));
        return self->finish();
      }
      self->sendError("too-many-waiting",
                      {"", "too many connections are waiting for hello; send hello at once"});
      self->closeAfterWrites(1013, "too many connections waiting for hello");
    });
  }

  // ---- ClientSink (any thread) ----
  void sendText(std::shared_ptr<const std::string> text) override {
    net::post(ws_.get_executor(),
              [self = this->shared_from_this(), text = std::move(text)] { self->queueText(text); });
  }
  void sendFrame(int view, std::shared_ptr<const std::vector<std::uint8_t>> frame) override {
    frameWaiting_[view] = true;
    net::post(ws_.get_executor(),
              [self = this->shared_from_this(), view, frame = std::move(frame)] {
                if (self->closed_) return;
                self->pendingFrames_[view] = frame;  // a newer frame replaces the one that waits
                self->pump();
              });
  }
  bool frameSlotFree(int view) const override { return !frameWaiting_[view]; }
  void close(int code, std::string reason) override {
    net::post(ws_.get_executor(),
              [self = this->shared_from_this(), code, reason = std::move(reason)] {
                self->closeAfterWrites(code, reason);
              });
  }

 private:
  // ---- handshake ----
  void readHandshake() {
    parser_.emplace();
    parser_->header_limit(16 * 1024);
    parser_->body_limit(0);
    Net::expiresAfter(beast::get_lowest_layer(ws_), kHelloTimeout);
    http::async_read(beast::get_lowest_layer(ws_), buffer_, *parser_,
                     [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                       if (!ec) self->onHandshakeRequest();
                     });
  }

  void refuse(http::status status, std::string body) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::content_type, "text/plain");
    res->set(http::field::connection, "close");
    res->body() = std::move(body) + "\n";
    res->prepare_payload();
    http::async_write(beast::get_lowest_layer(ws_), *res,
                      [self = this->shared_from_this(), res](beast::error_code, std::size_t) {
                        Net::shutdown(beast::get_lowest_layer(self->ws_));
                      });
  }

  bool originAllowed(std::string_view origin) const {
    if (origin.empty()) return true;  // not a browser; the token still decides
    for (const std::string& allowed : shared_.options.allowedOrigins)
      if (origin == allowed) return true;
    return false;
  }

  void onHandshakeRequest() {
    http::request<http::empty_body> req = parser_->release();
    // /ws/{doc} names the document in the URL, so that a proxy can route on it (a cluster);
    // the hello must then name the same one. /ws leaves it to the hello.
    std::string_view target(req.target().data(), req.target().size());
    target = target.substr(0, target.find('?'));
    if (target.starts_with("/ws/")) {
      urlDoc_ = std::string(target.substr(4));
      const bool plain =
          !urlDoc_->empty() && urlDoc_->size() <= 128 &&
          std::all_of(urlDoc_->begin(), urlDoc_->end(), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
          });
      if (!plain)
        return refuse(
            http::status::not_found,
            "the WebSocket is at /ws or /ws/ID (a document id: letters, digits, - and _)");
    } else if (target != "/ws") {
      return refuse(http::status::not_found, "the WebSocket is at /ws or /ws/ID");
    }
    if (!websocket::is_upgrade(req))
      return refuse(http::status::bad_request, "expected a WebSocket upgrade");
    const auto origin = req[http::field::origin];
    if (!originAllowed(std::string_view(origin.data(), origin.size())))
      return refuse(http::status::forbidden, "this Origin may not open the WebSocket");
    if (shared_.joined >= shared_.options.maxConnections)
      return refuse(http::status::service_unavailable, "too many connections");
    Net::expiresNever(beast::get_lowest_layer(ws_));
    websocket::stream_base::timeout timeouts;
    timeouts.handshake_timeout = std::chrono::seconds(10);
    timeouts.idle_timeout = std::chrono::seconds(120);
    timeouts.keep_alive_pings = true;
    ws_.set_option(timeouts);
    ws_.read_message_max(shared_.hub.limits().maxMessageBytes);
    ws_.auto_fragment(false);
    ws_.async_accept(req, [self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return self->finish();
      self->upgraded_ = true;
      self->helloTimer_.expires_after(kHelloTimeout);
      self->helloTimer_.async_wait([weak = std::weak_ptr<Connection>(self)](beast::error_code e) {
        auto c = weak.lock();
        if (e || !c || c->session_ || c->joining_) return;
        c->sendError("hello-first", {"", "no hello within 10 seconds"});
        c->closeAfterWrites(1008, "no hello");
      });
      self->doRead();
    });
  }

  // ---- reading ----
  void doRead() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      self->onRead(ec);
    });
  }

  void onRead(beast::error_code ec) {
    if (ec) return finish();  // closed, timed out, or over read_message_max (Beast sent 1009)
    if (!ws_.got_text()) {
      buffer_.consume(buffer_.size());
      sendError("bad-message", {"", "binary messages are not accepted; send JSON text"});
    } else {
      const std::string text = beast::buffers_to_string(buffer_.data());
      buffer_.consume(buffer_.size());
      handleTextSafely(text);
    }
    if (closing_) return;
    if (joining_) return;  // onJoined reads on
    // Past kMessagesPerSecond the next read waits: the client's messages queue in its own
    // socket (TCP pushes back), none is dropped, and each still gets its answer.
    const double wait = messageLimit_.takeDebt();
    if (wait <= 0) return doRead();
    readTimer_.expires_after(
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait)));
    readTimer_.async_wait([self = this->shared_from_this()](beast::error_code timerError) {
      if (!timerError && !self->closed_) self->doRead();
    });
  }

  /// The lobby place, the joined count and the queued bytes go back (idempotent).
  void releaseBudgets() {
    shared_.lobby.leave(ticket_);
    if (joined_) --shared_.joined;
    joined_ = false;
    shared_.queuedBytes -= queuedTextBytes_;
    queuedTextBytes_ = 0;
  }

  void finish() {
    if (closed_) return;
    closed_ = true;
    releaseBudgets();
    texts_.clear();
    slowTimer_.cancel();
    sendTimer_.cancel();
    helloTimer_.cancel();
    presenceTimer_.cancel();
    readTimer_.cancel();
    if (session_) session_->postLeave(clientId_);
    session_.reset();
  }

  // ---- messages ----
  /// handleText, with the catch-all: a bug or an exhausted resource answers `internal` to this
  /// client and leaves the connection (and the process) running.
  void handleTextSafely(const std::string& text) {
    try {
      handleText(text);
    } catch (...) {
      logUnexpected("a WebSocket message handler");
      try {
        sendError("internal", {"", kInternalErrorMessage});
      } catch (...) {
        logUnexpected("a WebSocket error reply");
      }
    }
  }

  void handleText(const std::string& text) {
    json partial;
    Result<json> parsed = protocol::parseJson(text, shared_.hub.limits().maxJsonValues, &partial);
    if (!parsed) {
      if (partial.is_null()) return sendError("bad-json", parsed.problems().front());
      // Over the value budget: answered by the seq when the message gave it before the bulk.
      const std::optional<std::int64_t> seq =
          partial.is_object() && partial.contains("seq") && partial["seq"].is_number_integer()
              ? std::optional<std::int64_t>(partial["seq"].get<std::int64_t>())
              : std::nullopt;
      if (isEdit(partial) && seq) return sendReject(*seq, "too-large", parsed.problems());
      return sendError("too-large", parsed.problems().front(), seq);
    }
    auto decoded = protocol::decodeClientMessage(parsed.value());
    if (auto* error = std::get_if<protocol::MessageError>(&decoded)) {
      if (isEdit(parsed.value()) && error->seq)
        return sendReject(*error->seq, error->code, error->problems);
      sendError(error->code, error->problems.front(), error->seq);
      // A hello that cannot be read is answered like any refused hello: error, then close.
      if (isFirstHello(parsed.value())) closeAfterWrites(1008, "bad hello");
      return;
    }
    std::visit([this](auto& m) { this->handle(m); }, std::get<protocol::ClientMessage>(decoded));
  }

  /// True for a message of type hello while this connection has not joined or begun to.
  bool isFirstHello(const json& message) const {
    return !session_ && !joining_ && message.is_object() && message.contains("type") &&
           message["type"] == "hello";
  }

  /// False (and says why) before hello; `seq` is echoed by requests that have one.
  bool requireSession(std::optional<std::int64_t> seq = std::nullopt) {
    if (session_) return true;
    sendError("hello-first", {"", "send hello first"}, seq);
    return false;
  }

  void handle(protocol::HelloMessage& m) {
    if (session_ || joining_) return sendError("bad-message", {"/type", "hello was already sent"});
    if (urlDoc_ && m.doc != *urlDoc_) {
      sendError("bad-message", {"/doc", "must be the document the URL names (" + *urlDoc_ + ")"});
      return closeAfterWrites(1008, "bad hello");
    }
    if (m.protocol != protocol::kProtocolVersion) {
      sendError(
          "protocol-version",
          {"/protocol", "unsupported protocol version " + std::to_string(m.protocol) +
                            "; this server speaks " + std::to_string(protocol::kProtocolVersion)});
      return closeAfterWrites(4002, "protocol version");
    }
    // Reading pauses until the document answers: the client's next messages wait in its socket
    // and are read once it has joined. Loading a document never holds this thread.
    joining_ = true;
    helloTimer_.cancel();
    // While nothing reads, these callbacks are what keeps the connection alive.
    const std::string docId = m.doc;  // m moves into the callback below
    shared_.hub.openAsync(docId, [self = this->shared_from_this(),
                                  hello = std::move(m)](Result<std::shared_ptr<Session>> s) {
      // Where another node's document is (a cluster): asked here, on the loader's thread, never
      // on an I/O thread.
      std::optional<OwnerAddress> owner;
      if (!s && s.error() == kMoved) owner = self->shared_.hub.ownerOf(hello.doc);
      net::post(self->ws_.get_executor(), [self, hello, s = std::move(s), owner]() mutable {
        self->onDocumentOpen(hello, std::move(s), owner);
      });
    });
  }

  void onDocumentOpen(const protocol::HelloMessage& m, Result<std::shared_ptr<Session>> session,
                      const std::optional<OwnerAddress>& owner) {
    if (closed_) return;
    if (!session) {
      if (session.error() == kMoved) {
        // Another live server owns it (a cluster): the client goes there.
        protocol::ErrorMessage moved{kMoved, "another server holds this document; connect there",
                                     "/doc", std::nullopt, std::nullopt};
        if (owner && !owner->wsUrl.empty()) moved.location = owner->wsUrl + "/ws/" + m.doc;
        send(moved);
        return closeAfterWrites(kDocumentMovedCloseCode, "the document is on another server");
      }
      const bool notFound = session.error() == kNotFound;
      sendError(notFound ? kNotFound : "storage",
                {"/doc", notFound ? "no document with this id" : session.error()});
      return closeAfterWrites(4004, "no such document");
    }
    const Grant grant = session.value()->grantFor(m.token, shared_.hub.ownerToken());
    const Role role = roleOf(grant);
    if (role == Role::None) {
      sendError("unauthorized", {"/token", "this token opens nothing here"});
      return closeAfterWrites(1008, "unauthorized");
    }
    // The author: the key the client kept from an earlier welcome, or a new one. Undo and
    // authorship follow the key's public id; the name is display only.
    const std::string key = m.authorKey ? *m.authorKey : randomToken();
    Author author{publicIdOf(key), m.name};
    const std::int64_t id = shared_.hub.nextClientId();
    const Limits& limits = shared_.hub.limits();
    const protocol::ServerLimits served{
        limits.maxMessageBytes, limits.maxStrokePoints, limits.maxClientsPerDocument,
        limits.opsPerSecond,    limits.opsBurst,        limits.maxFrameSide};
    std::shared_ptr<Session> joined = session.value();
    joined->postJoin(
        {id, author, role, grant, this->shared_from_this(), limits.maxClientsPerDocument, served,
         protocol::AuthorIdentity{author.id, key}},
        [self = this->shared_from_this(), joined, id, role, author](Result<bool> result) {
          net::post(self->ws_.get_executor(), [self, joined, id, role, author, result] {
            self->onJoined(joined, id, role, author, result);
          });
        });
  }

  /// The document answered the hello (its welcome, sent by the document, is queued already).
  void onJoined(const std::shared_ptr<Session>& session, std::int64_t id, Role role,
                const Author& author, const Result<bool>& result) {
    joining_ = false;
    if (!result) {
      sendError("too-many-clients", result.problems().front());
      return closeAfterWrites(4003, "document full");
    }
    if (closed_) {
      session->postLeave(id);  // it closed while joining
      return;
    }
    helloTimer_.cancel();
    shared_.lobby.leave(ticket_);
    if (!joined_) ++shared_.joined;
    joined_ = true;
    session_ = session;
    clientId_ = id;
    role_ = role;
    author_ = author;
    if (!closing_) doRead();
  }

  /// Edits share their gatekeeping: a session, the rate, the stroke size.
  bool admitEdit(std::int64_t seq) {
    if (!session_) {
      sendReject(seq, "hello-first", {{"", "send hello first"}});
      return false;
    }
    if (role_ == Role::Edit && !opLimit_.take()) {
      sendReject(seq, "rate-limited", {{"", "more than the ops per second this server allows"}});
      return false;
    }
    return true;
  }

  void handle(protocol::OpMessage& m) {
    if (!admitEdit(m.seq)) return;
    if (std::vector<Problem> limits = shared_.hub.checkOpLimits(m.op, session_->id());
        !limits.empty())
      return sendReject(m.seq, "invalid-op", prefixed(limits, "/op"));
    session_->postOp(clientId_, m.seq, std::move(m.op), std::move(m.drag));
  }

  void handle(protocol::UndoMessage& m) {
    if (!admitEdit(m.seq)) return;
    session_->postUndo(clientId_, m.seq, m.redo);
  }

  void handle(protocol::RestoreMessage& m) {
    if (!admitEdit(m.seq)) return;
    session_->postRestore(clientId_, m.seq, m.version);
  }

  /// A comment command: any joined client, held to the ops' rate whatever its role (a view
  /// token's reviewer comments too; the session checks the capability).
  bool admitComment(std::int64_t seq) {
    if (!session_) {
      sendReject(seq, "hello-first", {{"", "send hello first"}});
      return false;
    }
    if (!opLimit_.take()) {
      sendReject(seq, "rate-limited", {{"", "more than the ops per second this server allows"}});
      return false;
    }
    return true;
  }

  void handle(protocol::CommentMessage& m) {
    if (!admitComment(m.seq)) return;
    session_->postComment(clientId_, std::move(m));
  }

  void handle(protocol::ReplyMessage& m) {
    if (!admitComment(m.seq)) return;
    session_->postReply(clientId_, std::move(m));
  }

  void handle(protocol::ResolveMessage& m) {
    if (!admitComment(m.seq)) return;
    session_->postResolve(clientId_, std::move(m));
  }

  void handle(protocol::DeleteCommentMessage& m) {
    if (!admitComment(m.seq)) return;
    session_->postDeleteComment(clientId_, m);
  }

  void handle(protocol::SetNameMessage& m) {
    if (!requireSession()) return;
    author_.name = m.name;
    session_->postSetName(clientId_, std::move(m.name));
  }

  void handle(protocol::ViewMessage& m) {
    if (!requireSession()) return;
    if (m.camera) {
      std::vector<Problem> problems = validateOp(Document{}, SetCameraOp{*m.camera});
      if (!problems.empty()) return sendError("bad-message", problems.front());
    }
    // light and localLight are directions by decodeClientMessage (core's rule, types.h).
    if (!(m.planeExtent >= 0.01 && m.planeExtent <= 4))
      return sendError("bad-message", {"/planeExtent", "must be between 0.01 and 4"});
    shared_.frames.setView(clientId_, m);
  }

  void handle(protocol::FollowMessage& m) {
    if (!requireSession()) return;
    session_->postFollow(clientId_, m.client);
  }

  void handle(protocol::PresentMessage& m) {
    if (!requireSession()) return;
    session_->postPresent(clientId_, m.on);
  }

  void handle(protocol::PresenceMessage& m) {
    if (!requireSession()) return;
    protocol::PeerPresenceMessage presence;
    presence.tool = m.tool;
    presence.cursor = m.cursor;
    presence.config = m.config;
    pendingPresence_ = std::move(presence);
    const Clock::time_point now = Clock::now();
    if (now - lastPresence_ >= kPresenceInterval) return flushPresence();
    if (presenceArmed_) return;  // the timer sends the newest one
    presenceArmed_ = true;
    presenceTimer_.expires_at(lastPresence_ + kPresenceInterval);
    presenceTimer_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      self->presenceArmed_ = false;
      if (!ec) self->flushPresence();
    });
  }

  void flushPresence() {
    if (!pendingPresence_ || !session_) return;
    lastPresence_ = Clock::now();
    session_->postPresence(clientId_, std::move(*pendingPresence_));
    pendingPresence_.reset();
  }

  void handle(protocol::PickMessage& m) {
    if (!requireSession(m.seq)) return;
    std::weak_ptr<Connection> weak = this->shared_from_this();
    shared_.frames.pick(
        clientId_, m.x, m.y, [weak, seq = m.seq](protocol::PickResultMessage result) {
          auto self = weak.lock();
          if (!self) return;
          result.seq = seq;
          self->sendText(
              std::make_shared<const std::string>(protocol::encodeServerMessage(result)));
        });
  }

  void handle(protocol::WeightsMessage& m) {
    if (!requireSession(m.seq)) return;
    std::shared_ptr<const Document> doc = session_->snapshot();
    std::vector<Vec3> keys;
    for (const Configuration& c : doc->highlight.configs) keys.push_back(c.key);
    const KeyBlender blender(keys);
    const BlendWeights w = blender.weights(m.light);  // normalised as core does (types.h)
    protocol::WeightsResultMessage reply{m.seq, doc->version, {}, w.dominant()};
    for (int k = 0; k < w.count; ++k) reply.weights.push_back(w[k]);
    send(reply);
  }

  void handle(protocol::PingMessage& m) {
    if (!requireSession()) return;
    const auto ms = std::chrono::duration<double, std::milli>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
    send(protocol::PongMessage{m.t, ms});
  }

  void sendError(const std::string& code, const Problem& p,
                 std::optional<std::int64_t> seq = std::nullopt) {
    send(protocol::ErrorMessage{code, p.message, p.pointer, seq, std::nullopt});
  }
  void sendReject(std::int64_t seq, const std::string& code, const std::vector<Problem>& ps) {
    const Problem p = ps.empty() ? Problem{"", code} : ps.front();
    send(protocol::RejectMessage{seq, code, p.message, p.pointer});
  }
  /// Encodes a server message (protocol/server_messages.h) and queues it.
  void send(const protocol::ServerMessage& message) {
    queueText(std::make_shared<const std::string>(protocol::encodeServerMessage(message)));
  }

  // ---- writing (strand only) ----
  void queueText(std::shared_ptr<const std::string> text) {
    if (closed_ || closing_ || draining_) return;
    const std::size_t size = text->size();
    queuedTextBytes_ += size;
    const std::size_t total = shared_.queuedBytes += size;
    texts_.push_back(std::move(text));
    // Over its own bound, or over the server's while holding more than its fair share: this
    // client is not reading what it is sent.
    if (queuedTextBytes_ > kMaxQueuedTextBytes ||
        (total > shared_.options.maxQueuedBytes && queuedTextBytes_ > kFairQueuedTextBytes))
      return tooSlow();
    pump();
  }

  void popText() {
    queuedTextBytes_ -= texts_.front()->size();
    shared_.queuedBytes -= texts_.front()->size();
    texts_.pop_front();
  }

  /// The client does not read its socket: what waits for it is dropped at once (memory goes
  /// back now), it is told why with close code 4008 once the write in flight ends, and if that
  /// write does not end within kSlowCloseTimeout the connection is cut.
  void tooSlow() {
    draining_ = true;
    while (!texts_.empty()) popText();
    for (auto& f : pendingFrames_) f.reset();
    texts_.push_back(std::make_shared<const std::string>(protocol::encodeServerMessage(
        protocol::ErrorMessage{"too-slow", "this client did not read its socket; it is closed", "",
                               std::nullopt, std::nullopt})));
    queuedTextBytes_ += texts_.back()->size();
    shared_.queuedBytes += texts_.back()->size();
    closeCode_ = 4008;
    closeReason_ = "too slow";
    slowTimer_.expires_after(kSlowCloseTimeout);
    slowTimer_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (ec || self->closed_) return;
      Net::cut(beast::get_lowest_layer(self->ws_));
      self->finish();
    });
    sendTimer_.cancel();  // a writer waiting for room goes on at once
    pump();
  }

  void closeAfterWrites(int code, const std::string& reason) {
    if (closed_ || closing_) return;
    closeCode_ = code;
    closeReason_ = reason;
    pump();
  }

  // Every message goes out in frames small enough to fit in the socket's send buffer at once
  // (the message's first frame is text or binary, the rest continuations): a write never waits
  // for a client that does not read, so a close frame can always follow the last one written,
  // and a client too slow to read is told why (4008) instead of losing its stream mid-message.

  std::size_t unsentBytes() { return Net::unsentBytes(beast::get_lowest_layer(ws_)); }
  std::size_t sendBufferBytes() { return Net::sendBufferBytes(beast::get_lowest_layer(ws_)); }

  void pump() {
    if (writing_ || closed_) return;
    if (draining_ && outgoing_) {
      // Too slow: a message half sent is cut short by the close frame (RFC 6455 5.4 allows a
      // control frame between a message's frames; the close reason says why); one not begun
      // is dropped and the too-slow error goes first.
      const bool begun = outgoingSent_ > 0;
      outgoing_.reset();
      outgoingText_.reset();
      if (begun && closeCode_) return startClose();
    }
    if (!outgoing_) {
      if (!texts_.empty()) {
        outgoingText_ = texts_.front();
        popText();
        outgoing_ = std::span<const std::uint8_t>(
            reinterpret_cast<const std::uint8_t*>(outgoingText_->data()), outgoingText_->size());
        outgoingView_ = -1;
      } else if (closeCode_) {
        return startClose();
      } else {
        for (int view = 0; view < 2 && !outgoing_; ++view) {
          if (!pendingFrames_[view]) continue;
          writingFrame_ = *pendingFrames_[view];
          pendingFrames_[view].reset();
          setFrameNumber(writingFrame_, ++frameNumber_);
          outgoing_ = std::span<const std::uint8_t>(writingFrame_);
          outgoingView_ = view;
        }
        if (!outgoing_) return;
      }
      outgoingSent_ = 0;
      ws_.binary(outgoingView_ >= 0);
    }
    // Room in the send buffer, keeping kCloseReserve for the too-slow error and close frame.
    const std::size_t capacity = sendBufferBytes();
    const std::size_t used = unsentBytes() + (draining_ ? 0 : kCloseReserve);
    const std::size_t room = capacity > used ? capacity - used : 0;
    const std::size_t left = outgoing_->size() - outgoingSent_;
    // A message that fits in half the buffer starts only once it fits whole, so a client that
    // falls behind does so between messages and still gets the too-slow error; a longer one
    // goes as room comes.
    const bool whole = outgoingSent_ == 0 && outgoing_->size() <= capacity / 2;
    if (room < (whole ? left : std::min(left, kMinFrameBytes))) {
      // The client is behind: look again shortly (the message waits, whole, in this process).
      writing_ = true;
      sendTimer_.expires_after(kSendPoll);
      sendTimer_.async_wait([self = this->shared_from_this()](beast::error_code) {
        self->writing_ = false;  // cancelled (too slow, or closed) or time to look again
        if (!self->closed_) self->pump();
      });
      return;
    }
    // A message that fits goes as one frame (what most clients expect); a longer one in frames
    // of at most kMaxFrameBytes, each as room comes.
    const std::size_t chunk = whole ? left : std::min({left, room, kMaxFrameBytes});
    const bool fin = outgoingSent_ + chunk == outgoing_->size();
    writing_ = true;
    ws_.async_write_some(fin, net::buffer(outgoing_->data() + outgoingSent_, chunk),
                         [self = this->shared_from_this(), chunk, fin](
                             beast::error_code ec, std::size_t) { self->onWrite(ec, chunk, fin); });
  }

  void startClose() {
    closing_ = true;
    writing_ = true;
    ws_.async_close(
        websocket::close_reason(static_cast<websocket::close_code>(*closeCode_), closeReason_),
        [self = this->shared_from_this()](beast::error_code) {
          self->writing_ = false;
          self->finish();
        });
    closeCode_.reset();
  }

  void onWrite(beast::error_code ec, std::size_t chunk, bool fin) {
    writing_ = false;
    outgoingSent_ += chunk;
    if (fin) {
      const int view = outgoingView_;
      outgoing_.reset();
      outgoingText_.reset();
      if (view >= 0) {
        frameWaiting_[view] = pendingFrames_[view] != nullptr;
        shared_.frames.wake();
      }
    }
    if (ec) {
      closing_ = true;
      return finish();
    }
    pump();
  }

  websocket::stream<Stream> ws_;
  Shared& shared_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  net::steady_timer helloTimer_;
  net::steady_timer presenceTimer_;
  net::steady_timer readTimer_;        ///< paces reads past kMessagesPerSecond
  net::steady_timer slowTimer_;        ///< cuts a too-slow client whose last write never ends
  std::uint64_t ticket_ = 0;           ///< its place in the lobby until hello
  bool upgraded_ = false;              ///< the WebSocket handshake is done
  std::optional<std::string> urlDoc_;  ///< the document /ws/{doc} named
  bool joined_ = false;                ///< hello was answered with welcome
  bool draining_ = false;              ///< too slow: nothing more is queued
  RateLimit opLimit_;
  RateLimit messageLimit_;

  std::shared_ptr<Session> session_;
  std::int64_t clientId_ = 0;
  Role role_ = Role::None;
  Author author_;
  bool joining_ = false;  ///< hello is being answered; reading waits

  std::deque<std::shared_ptr<const std::string>> texts_;
  std::size_t queuedTextBytes_ = 0;
  std::array<std::shared_ptr<const std::vector<std::uint8_t>>, 2> pendingFrames_;
  std::array<std::atomic<bool>, 2> frameWaiting_{};
  std::vector<std::uint8_t> writingFrame_;
  /// The message being written, frame by frame: its bytes (a text or writingFrame_), how many
  /// went, and its view (-1: text).
  std::optional<std::span<const std::uint8_t>> outgoing_;
  std::shared_ptr<const std::string> outgoingText_;
  std::size_t outgoingSent_ = 0;
  int outgoingView_ = -1;
  net::steady_timer sendTimer_;  ///< waits for room in the send buffer
  std::uint32_t frameNumber_ = 0;
  bool writing_ = false;
  bool closing_ = false;
  bool closed_ = false;
  std::optional<int> closeCode_;
  std::string closeReason_;

  std::optional<protocol::PeerPresenceMessage> pendingPresence_;
  Clock::time_point lastPresence_{};
  bool presenceArmed_ = false;
};

}  // namespace glint::server::ws
