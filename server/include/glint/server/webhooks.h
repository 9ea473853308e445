// Webhooks (docs/protocol.md, "Webhooks"): a document's owner registers a URL and the events it
// wants (a version named, a comment resolved); each such event of the document is POSTed to the
// URL as JSON, signed with the hook's secret, by one background thread, so that no actor, I/O
// thread or REST worker ever waits for somebody else's server.
//
// Signing follows the scheme of Stripe's and GitHub's webhooks: the header
//   X-Glint-Signature: t=<unix seconds>,v1=<hex HMAC-SHA256(secret, "<t>." + body)>
// lets the receiver check, with nothing but the secret, that the body came from this server
// unchanged and when it was sent (a receiver refuses a `t` too far from its clock, so an old
// delivery cannot be replayed). Each delivery has its own id (X-Glint-Delivery), the same on
// every attempt, so a receiver that saw it already can ignore a retry.
//
// Delivery is at least once while the process runs: an answer outside 2xx (or none within the
// timeout) is retried with exponential backoff; a 4xx other than 408 and 429 is final (the
// receiver refused it). The queue is bounded: past it, an event is dropped and counted, never
// waited for. Deliveries still queued when the process stops are lost (logged).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "glint/core/result.h"
#include "glint/protocol/limits.h"
#include "glint/server/document_events.h"
#include "glint/server/store.h"

namespace glint::server {

/// The events a hook may ask for (their names on the wire).
inline constexpr std::string_view kWebhookEvents[] = {"version-named", "comment-resolved"};

/// The URL a hook may post to: http:// or https://, a host, at most kMaxWebhookUrlBytes, no
/// user name or password, no fragment, no spaces or control characters. Problems at "".
inline constexpr std::size_t kMaxWebhookUrlBytes = protocol::limits::kMaxWebhookUrlBytes;
std::vector<Problem> webhookUrlProblems(std::string_view url);

/// "t=<timestampS>,v1=<hex HMAC-SHA256(secret, "<timestampS>." + body)>".
std::string webhookSignature(std::string_view secret, std::int64_t timestampS,
                             std::string_view body);

/// What a hook's deliveries came to, for its owner (GET .../webhooks).
struct WebhookStatus {
  std::int64_t deliveries = 0;  ///< answered 2xx
  std::int64_t failures = 0;    ///< given up (after the last attempt, or a final 4xx)
  int lastStatus = 0;           ///< the last attempt's HTTP status; 0: no answer
  std::string lastError;        ///< the last attempt's problem ("" when it was answered 2xx)
  std::int64_t lastMs = 0;      ///< when it ended
};

class WebhookSender {
 public:
  struct Options {
    std::size_t maxQueued = 1000;
    std::chrono::milliseconds timeout{5000};  ///< connect, read and write, each
    int maxAttempts = 5;
    std::chrono::milliseconds firstRetry{1000};  ///< then x4 per attempt
  };
  /// One HTTP POST: the status answered, or 0 with `error` set when there was no answer.
  using Post = std::function<int(const std::string& url, const std::string& body,
                                 const std::vector<std::pair<std::string, std::string>>& headers,
                                 std::chrono::milliseconds timeout, std::string& error)>;

  /// `post` defaults to cpp-httplib's client (http and https).
  explicit WebhookSender(Options options, Post post = {});
  ~WebhookSender();
  WebhookSender(const WebhookSender&) = delete;
  WebhookSender& operator=(const WebhookSender&) = delete;

  /// Queues one delivery of `event` with the JSON text `body` (the payload: docs/protocol.md)
  /// and its id (X-Glint-Delivery); false when the queue is full (the event is dropped and
  /// counted).
  bool enqueue(const Webhook& hook, const std::string& event, std::string deliveryId,
               std::string body);

  /// Waits until nothing is queued or in flight (tests), at most `limit`.
  bool drain(std::chrono::milliseconds limit);
  std::optional<WebhookStatus> status(std::int64_t hookId) const;
  std::int64_t dropped() const;

 private:
  struct Delivery {
    Webhook hook;
    std::string event;
    std::string body;
    std::string id;
    int attempt = 0;
    std::chrono::steady_clock::time_point due;
  };
  void run();
  void attempt(Delivery& delivery);
  /// Keeps queue_ ordered by due time (the caller holds mutex_).
  void insertByDue(Delivery delivery);

  Options options_;
  Post post_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::deque<Delivery> queue_;  ///< by due time
  int inFlight_ = 0;
  bool stopping_ = false;
  std::int64_t dropped_ = 0;
  std::int64_t nextDelivery_ = 1;
  std::map<std::int64_t, WebhookStatus> status_;
  std::thread thread_;
};

/// The webhooks of every document: kept in the store, delivered by a WebhookSender. As a
/// DocumentListener it hears each live document's events, and hands each one a hook asks for
/// to the sender; it reads the document's hooks from the store then (events are rare, and in a
/// cluster another node may have registered one).
class Webhooks : public DocumentListener {
 public:
  Webhooks(Store& store, WebhookSender::Options options = {}, WebhookSender::Post post = {});

  /// Why a hook was not registered: the request's fields (problems name them: "/url",
  /// "/events/1"), the document's budget (limits::kMaxWebhooks, checked first) or the store.
  enum class Refusal { None, BadField, Budget, Storage };
  struct Added {
    Refusal refusal = Refusal::None;
    std::vector<Problem> problems;
    Webhook hook;  ///< when registered
  };
  /// Registers a hook with a new random secret (answered here, never again).
  Added add(const std::string& docId, const std::string& url,
            const std::vector<std::string>& events);
  Result<bool> remove(const std::string& docId, std::int64_t hookId);
  std::vector<Webhook> list(const std::string& docId);
  const WebhookSender& sender() const { return sender_; }

  void onDocumentEvent(const std::string& docId, const DocumentEvent& event) override;

 private:
  void deliver(const std::string& docId, const std::string& event, const std::string& dataJson);

  Store& store_;
  WebhookSender sender_;
};

}  // namespace glint::server
