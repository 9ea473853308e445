// The webhook sender (webhooks.h) with a fake HTTP client: signatures, headers, retries with
// backoff, final refusals, the bounded queue, and the URL rules.
#include "glint/server/webhooks.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace glint::server {
namespace {

using namespace std::chrono_literals;
using Headers = std::vector<std::pair<std::string, std::string>>;

std::string header(const Headers& headers, const std::string& name) {
  for (const auto& [n, v] : headers)
    if (n == name) return v;
  return "";
}

// A value computed apart (Python: hmac.new(b"whsec-test", b'1766361600.{"event":
// "version-named"}', hashlib.sha256).hexdigest()).
TEST(Webhooks, TheSignatureIsHmacSha256OfTheTimestampAndTheBody) {
  EXPECT_EQ(webhookSignature("whsec-test", 1766361600, R"({"event":"version-named"})"),
            "t=1766361600,v1=f80b8423ce6d13cb787559b97e5033819e2ece7801ab73b51fe84587706d2f0f");
  EXPECT_NE(webhookSignature("whsec-test", 1766361601, R"({"event":"version-named"})"),
            webhookSignature("whsec-test", 1766361600, R"({"event":"version-named"})"));
  EXPECT_NE(webhookSignature("other", 1766361600, R"({"event":"version-named"})"),
            webhookSignature("whsec-test", 1766361600, R"({"event":"version-named"})"));
}

TEST(Webhooks, UrlsAreHttpOrHttpsWithAHostAndNothingSecretInThem) {
  for (const char* good : {"http://127.0.0.1:8080/hook", "https://example.com",
                           "https://[::1]:9/x?y=1", "http://ci.studio.internal/glint/events"})
    EXPECT_TRUE(webhookUrlProblems(good).empty()) << good;
  for (const char* bad : {"ftp://example.com/", "example.com/hook", "http://", "http:///path",
                          "http://user:pw@example.com/", "http://example.com/a b",
                          "http://example.com/#frag", "http://example.com:0/",
                          "http://example.com:99999/", "http://[::1/", "javascript:alert(1)"})
    EXPECT_FALSE(webhookUrlProblems(bad).empty()) << bad;
  EXPECT_FALSE(webhookUrlProblems("http://e.com/" + std::string(kMaxWebhookUrlBytes, 'a')).empty());
}

struct FakeReceiver {
  std::mutex mutex;
  std::vector<int> answers;  ///< per call; past the end: 200
  std::vector<Headers> calls;
  std::vector<std::string> bodies;
  std::vector<std::chrono::steady_clock::time_point> times;

  WebhookSender::Post post() {
    return [this](const std::string&, const std::string& body, const Headers& headers,
                  std::chrono::milliseconds, std::string& error) {
      std::lock_guard lock(mutex);
      calls.push_back(headers);
      bodies.push_back(body);
      times.push_back(std::chrono::steady_clock::now());
      const std::size_t i = calls.size() - 1;
      const int status = i < answers.size() ? answers[i] : 200;
      if (status == 0) error = "Connection";
      return status;
    };
  }
};

Webhook hook() {
  return Webhook{7, "doc-1", "http://127.0.0.1:1/hook", {"version-named"}, "whsec-test", 1};
}

TEST(Webhooks, ADeliveryIsSignedAndNamesItsEventAndId) {
  FakeReceiver receiver;
  WebhookSender sender({}, receiver.post());
  ASSERT_TRUE(sender.enqueue(hook(), "version-named", "d-test", R"({"event":"version-named"})"));
  ASSERT_TRUE(sender.drain(5s));
  ASSERT_EQ(receiver.calls.size(), 1u);
  const Headers& h = receiver.calls[0];
  EXPECT_EQ(header(h, "X-Glint-Event"), "version-named");
  EXPECT_EQ(header(h, "X-Glint-Delivery").rfind("d-", 0), 0u);
  const std::string signature = header(h, "X-Glint-Signature");
  const std::size_t comma = signature.find(',');
  ASSERT_NE(comma, std::string::npos) << signature;
  const std::int64_t t = std::stoll(signature.substr(2, comma - 2));
  EXPECT_EQ(signature, webhookSignature("whsec-test", t, receiver.bodies[0]));
  const std::int64_t now = std::chrono::duration_cast<std::chrono::seconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
  EXPECT_LE(std::abs(now - t), 5);
  EXPECT_EQ(sender.status(7)->deliveries, 1);
}

TEST(Webhooks, FailuresAreRetriedWithBackoffUnderTheSameDeliveryId) {
  FakeReceiver receiver;
  receiver.answers = {503, 0, 200};
  WebhookSender::Options options;
  options.firstRetry = 20ms;
  WebhookSender sender(options, receiver.post());
  ASSERT_TRUE(sender.enqueue(hook(), "version-named", "d-test", "{}"));
  ASSERT_TRUE(sender.drain(5s));
  ASSERT_EQ(receiver.calls.size(), 3u);
  EXPECT_EQ(header(receiver.calls[0], "X-Glint-Delivery"),
            header(receiver.calls[2], "X-Glint-Delivery"));
  EXPECT_EQ(header(receiver.calls[2], "X-Glint-Attempt"), "3");
  // 20 ms, then 80 ms.
  EXPECT_GE(receiver.times[1] - receiver.times[0], 20ms);
  EXPECT_GE(receiver.times[2] - receiver.times[1], 80ms);
  const WebhookStatus s = *sender.status(7);
  EXPECT_EQ(s.deliveries, 1);
  EXPECT_EQ(s.failures, 0);
  EXPECT_EQ(s.lastStatus, 200);
}

TEST(Webhooks, ARefusalIsFinalAndTheAttemptsAreBounded) {
  FakeReceiver receiver;
  receiver.answers = {400, 500, 500, 500};
  WebhookSender::Options options;
  options.firstRetry = 1ms;
  options.maxAttempts = 3;
  WebhookSender sender(options, receiver.post());
  ASSERT_TRUE(sender.enqueue(hook(), "version-named", "d-test", "{}"));  // 400: given up at once
  ASSERT_TRUE(sender.drain(5s));
  EXPECT_EQ(receiver.calls.size(), 1u);
  ASSERT_TRUE(sender.enqueue(hook(), "version-named", "d-test", "{}"));  // 500 x 3: given up
  ASSERT_TRUE(sender.drain(5s));
  EXPECT_EQ(receiver.calls.size(), 4u);
  const WebhookStatus s = *sender.status(7);
  EXPECT_EQ(s.failures, 2);
  EXPECT_EQ(s.lastStatus, 500);
  EXPECT_EQ(s.lastError, "answered HTTP 500");
}

TEST(Webhooks, AFullQueueDropsAndCountsInsteadOfWaiting) {
  std::atomic<bool> release{false};
  WebhookSender::Options options;
  options.maxQueued = 2;
  WebhookSender sender(options, [&](const std::string&, const std::string&, const Headers&,
                                    std::chrono::milliseconds, std::string&) {
    while (!release) std::this_thread::sleep_for(1ms);
    return 200;
  });
  int taken = 0;
  for (int i = 0; i < 6; ++i)
    taken += sender.enqueue(hook(), "version-named", "d-test", "{}") ? 1 : 0;
  // One in flight (perhaps), two queued; the rest dropped.
  EXPECT_LE(taken, 3);
  EXPECT_EQ(sender.dropped(), 6 - taken);
  release = true;
  EXPECT_TRUE(sender.drain(5s));
}

}  // namespace
}  // namespace glint::server
