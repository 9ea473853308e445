// Webhook delivery (webhooks.h): signing with libcrypto's HMAC, posting with cpp-httplib's
// client (its heavy header stays in this translation unit and rest_server.cpp).
#include "glint/server/webhooks.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <set>
#include <variant>

#include <httplib.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <nlohmann/json.hpp>

#include "glint/server/tokens.h"
#include "unexpected.h"

namespace glint::server {

std::vector<Problem> webhookUrlProblems(std::string_view url) {
  auto problem = [](std::string message) { return std::vector<Problem>{{"", std::move(message)}}; };
  if (url.size() > kMaxWebhookUrlBytes)
    return problem("must be at most " + std::to_string(kMaxWebhookUrlBytes) + " bytes long, not " +
                   std::to_string(url.size()));
  std::string_view rest;
  if (url.rfind("http://", 0) == 0)
    rest = url.substr(7);
  else if (url.rfind("https://", 0) == 0)
    rest = url.substr(8);
  else
    return problem("must start with http:// or https://");
  for (const char c : url)
    if (static_cast<unsigned char>(c) <= 0x20 || c == 0x7f)
      return problem("must not hold spaces or control characters");
  if (url.find('#') != std::string_view::npos) return problem("must not hold a fragment (#...)");
  const std::string_view authority = rest.substr(0, rest.find_first_of("/?"));
  if (authority.find('@') != std::string_view::npos)
    return problem("must not hold a user name or password (the signature authenticates)");
  std::string_view host = authority;
  if (!host.empty() && host.front() == '[') {
    const std::size_t close = host.find(']');
    if (close == std::string_view::npos) return problem("has an unclosed [IPv6 address]");
    const std::string_view after = host.substr(close + 1);
    if (!after.empty() && after.front() != ':') return problem("has a bad port");
    host = host.substr(0, close + 1);
  } else if (const std::size_t colon = host.rfind(':'); colon != std::string_view::npos) {
    const std::string_view port = host.substr(colon + 1);
    if (port.empty() || port.size() > 5 ||
        !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        std::stoi(std::string(port)) < 1 || std::stoi(std::string(port)) > 65535)
      return problem("has a bad port (1 to 65535)");
    host = host.substr(0, colon);
  }
  if (host.empty()) return problem("must name a host");
  return {};
}

std::string webhookSignature(std::string_view secret, std::int64_t timestampS,
                             std::string_view body) {
  const std::string t = std::to_string(timestampS);
  std::string message;
  message.reserve(t.size() + 1 + body.size());
  message.append(t).append(".").append(body);
  unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  HMAC(EVP_sha256(), secret.data(), static_cast<int>(secret.size()),
       reinterpret_cast<const unsigned char*>(message.data()), message.size(), mac, &size);
  std::string hex;
  hex.reserve(2 * size);
  for (unsigned int i = 0; i < size; ++i) {
    char byte[3];
    std::snprintf(byte, sizeof byte, "%02x", mac[i]);
    hex += byte;
  }
  return "t=" + t + ",v1=" + hex;
}

namespace {

/// cpp-httplib's client: http and https (certificates checked against the system's CAs), no
/// redirects followed (a hook's URL is the one its owner gave).
int httpPost(const std::string& url, const std::string& body,
             const std::vector<std::pair<std::string, std::string>>& headers,
             std::chrono::milliseconds timeout, std::string& error) {
  const std::size_t schemeEnd = url.find("://");
  const std::size_t pathStart = url.find_first_of("/?", schemeEnd + 3);
  const std::string origin = url.substr(0, pathStart);
  std::string path = pathStart == std::string::npos ? "/" : url.substr(pathStart);
  if (path.front() == '?') path = "/" + path;
  httplib::Client client(origin);
  client.set_connection_timeout(timeout);
  client.set_read_timeout(timeout);
  client.set_write_timeout(timeout);
  client.set_follow_location(false);
  client.set_keep_alive(false);
  httplib::Headers sent;
  for (const auto& [name, value] : headers) sent.emplace(name, value);
  const httplib::Result result = client.Post(path, sent, body, "application/json");
  if (!result) {
    error = httplib::to_string(result.error());
    return 0;
  }
  return result->status;
}

std::int64_t nowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

WebhookSender::WebhookSender(Options options, Post post)
    : options_(options), post_(post ? std::move(post) : Post(httpPost)) {
  thread_ = std::thread([this] { run(); });
}

WebhookSender::~WebhookSender() {
  std::size_t lost = 0;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    lost = queue_.size();
  }
  wake_.notify_all();
  thread_.join();
  if (lost > 0)
    std::cerr << "glint serve: " << lost << " webhook deliveries were still queued at exit\n";
}

bool WebhookSender::enqueue(const Webhook& hook, const std::string& event, std::string deliveryId,
                            std::string body) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || queue_.size() >= options_.maxQueued) {
      ++dropped_;
      return false;
    }
    insertByDue(Delivery{hook, event, std::move(body), std::move(deliveryId), 0,
                         std::chrono::steady_clock::now()});
  }
  wake_.notify_one();
  return true;
}

bool WebhookSender::drain(std::chrono::milliseconds limit) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, limit, [this] { return queue_.empty() && inFlight_ == 0; });
}

std::optional<WebhookStatus> WebhookSender::status(std::int64_t hookId) const {
  std::lock_guard lock(mutex_);
  const auto it = status_.find(hookId);
  if (it == status_.end()) return std::nullopt;
  return it->second;
}

std::int64_t WebhookSender::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

void WebhookSender::run() {
  std::unique_lock lock(mutex_);
  while (true) {
    if (stopping_) return;
    if (queue_.empty()) {
      idle_.notify_all();
      wake_.wait(lock);
      continue;
    }
    const auto due = queue_.front().due;
    if (due > std::chrono::steady_clock::now()) {
      wake_.wait_until(lock, due);
      continue;
    }
    Delivery delivery = std::move(queue_.front());
    queue_.pop_front();
    ++inFlight_;
    lock.unlock();
    attempt(delivery);
    lock.lock();
    --inFlight_;
  }
}

void WebhookSender::attempt(Delivery& delivery) {
  ++delivery.attempt;
  const std::int64_t sentMs = nowMs();
  const std::vector<std::pair<std::string, std::string>> headers = {
      {"User-Agent", "glint-webhooks/1"},
      {"X-Glint-Event", delivery.event},
      {"X-Glint-Delivery", delivery.id},
      {"X-Glint-Attempt", std::to_string(delivery.attempt)},
      {"X-Glint-Signature", webhookSignature(delivery.hook.secret, sentMs / 1000, delivery.body)}};
  std::string error;
  int status = 0;
  try {
    status = post_(delivery.hook.url, delivery.body, headers, options_.timeout, error);
  } catch (...) {
    error = logUnexpected("a webhook delivery");
  }
  const bool delivered = status >= 200 && status < 300;
  const bool final = delivered ||
                     (status >= 400 && status < 500 && status != 408 && status != 429) ||
                     delivery.attempt >= options_.maxAttempts;
  if (!delivered && error.empty()) error = "answered HTTP " + std::to_string(status);
  std::lock_guard lock(mutex_);
  WebhookStatus& s = status_[delivery.hook.id];
  s.lastStatus = status;
  s.lastError = delivered ? "" : error;
  s.lastMs = nowMs();
  if (delivered) ++s.deliveries;
  if (final) {
    if (!delivered) ++s.failures;
    return;
  }
  std::chrono::milliseconds wait = options_.firstRetry;
  for (int i = 1; i < delivery.attempt; ++i) wait *= 4;
  delivery.due = std::chrono::steady_clock::now() + wait;
  insertByDue(std::move(delivery));
  wake_.notify_one();
}

void WebhookSender::insertByDue(Delivery delivery) {
  const auto at = std::upper_bound(
      queue_.begin(), queue_.end(), delivery.due,
      [](std::chrono::steady_clock::time_point t, const Delivery& d) { return t < d.due; });
  queue_.insert(at, std::move(delivery));
}

// ---- Webhooks ------------------------------------------------------------------------------

Webhooks::Webhooks(Store& store, WebhookSender::Options options, WebhookSender::Post post)
    : store_(store), sender_(options, std::move(post)) {}

Webhooks::Added Webhooks::add(const std::string& docId, const std::string& url,
                              const std::vector<std::string>& events) {
  constexpr std::size_t kMost = protocol::limits::kMaxWebhooks;
  if (store_.webhooks(docId).size() >= kMost)
    return {Refusal::Budget,
            {{"", "this document has " + std::to_string(kMost) +
                      " webhooks, the most it may hold; delete one first"}},
            {}};
  std::vector<Problem> problems;
  for (Problem& p : webhookUrlProblems(url)) problems.push_back({"/url", std::move(p.message)});
  if (events.empty()) problems.push_back({"/events", "must name at least one event"});
  std::set<std::string> seen;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const std::string at = "/events/" + std::to_string(i);
    if (std::find(std::begin(kWebhookEvents), std::end(kWebhookEvents), events[i]) ==
        std::end(kWebhookEvents)) {
      std::string known;
      for (std::string_view e : kWebhookEvents)
        known += (known.empty() ? "" : ", ") + std::string(e);
      problems.push_back({at, "must be one of: " + known});
    } else if (!seen.insert(events[i]).second) {
      problems.push_back({at, "names " + events[i] + " twice"});
    }
  }
  if (!problems.empty()) return {Refusal::BadField, std::move(problems), {}};
  Webhook hook{0, docId, url, events, "whsec_" + randomToken(), nowMs()};
  Result<std::int64_t> id = store_.addWebhook(docId, hook);
  if (!id) return {Refusal::Storage, id.problems(), {}};
  hook.id = id.value();
  return {Refusal::None, {}, std::move(hook)};
}

Result<bool> Webhooks::remove(const std::string& docId, std::int64_t hookId) {
  return store_.deleteWebhook(docId, hookId);
}

std::vector<Webhook> Webhooks::list(const std::string& docId) {
  return store_.webhooks(docId);
}

void Webhooks::onDocumentEvent(const std::string& docId, const DocumentEvent& event) {
  try {
    if (const auto* named = std::get_if<events::VersionNamed>(&event)) {
      deliver(docId, "version-named",
              nlohmann::json{{"name", named->name},
                             {"version", named->version},
                             {"author", named->author},
                             {"author_name", named->authorName},
                             {"time_ms", named->timeMs}}
                  .dump());
    } else if (const auto* resolved = std::get_if<events::CommentResolved>(&event)) {
      deliver(docId, "comment-resolved",
              nlohmann::json{{"comment", resolved->comment},
                             {"author", resolved->author},
                             {"author_name", resolved->authorName},
                             {"time_ms", resolved->timeMs}}
                  .dump());
    }
  } catch (...) {
    // On the actor's thread: a hook's trouble must never reach the document.
    logUnexpected("a webhook event");
  }
}

void Webhooks::deliver(const std::string& docId, const std::string& event,
                       const std::string& dataJson) {
  for (const Webhook& hook : store_.webhooks(docId)) {
    if (std::find(hook.events.begin(), hook.events.end(), event) == hook.events.end()) continue;
    const std::string delivery = "d-" + randomId();
    const nlohmann::json body = {{"event", event},     {"delivery", delivery},
                                 {"document", docId},  {"webhook", hook.id},
                                 {"time_ms", nowMs()}, {"data", nlohmann::json::parse(dataJson)}};
    if (!sender_.enqueue(hook, event, delivery, body.dump()))
      std::cerr << "glint serve: webhook " << hook.id << " of " << docId << ": " << event
                << " dropped (the delivery queue is full)\n";
  }
}

}  // namespace glint::server
