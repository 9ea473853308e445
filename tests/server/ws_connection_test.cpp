// One WebSocket connection (ws_connection.h) over Beast's test::stream instead of a TCP socket:
// the handshake, hello and welcome with an author key, the answers to bad messages, an op's ack
// and its peer's op message, and the close of a client whose token opens nothing. The server
// side runs on an io_context thread of the test; the client is Beast's own synchronous
// websocket::stream on the other end of the test stream. The document's actor runs inline and
// the frame service on a painting queue (no GL). Black-box tests of the real binary over TCP:
// test_*.py.
#include "ws_connection.h"

#include <gtest/gtest.h>

#include <boost/beast/_experimental/test/stream.hpp>

#include <filesystem>
#include <thread>

#include "glint/core/examples.h"
#include "painting_queue.h"
#include "recording_sink.h"

namespace glint::server::ws {

/// Beast's test stream has no peer address, deadlines or kernel send buffer: the connection
/// sees an empty buffer of the size the server asks for.
template <>
struct Transport<beast::test::stream> {
  static std::string peerAddress(beast::test::stream&) { return "test"; }
  static void expiresAfter(beast::test::stream&, std::chrono::seconds) {}
  static void expiresNever(beast::test::stream&) {}
  static void cut(beast::test::stream& s) { s.close(); }
  static void shutdown(beast::test::stream& s) { s.close(); }
  static std::size_t unsentBytes(beast::test::stream&) { return 0; }
  static std::size_t sendBufferBytes(beast::test::stream&) { return kSendBufferBytes; }
};

namespace {

using nlohmann::json;
constexpr const char* kOwner = "owner-token-owner-token-owner-tok";

class WsConnectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = freshTestDir("ws-connection");
    store = std::move(Store::open(dir).value());
    hub = std::make_unique<Hub>(*store, &frames, Limits{}, kOwner);
    record = hub->create("doc", makeDefaultDocument(), "doc").value();
    shared.reset(new Shared{*hub, frames, WsServerOptions{}});
    work.emplace(ioc.get_executor());
    io = std::thread([this] { ioc.run(); });
  }
  void TearDown() override {
    work.reset();
    io.join();
    shared.reset();
    hub.reset();
    store.reset();
    std::filesystem::remove_all(dir);
  }

  /// A client: a connection on the server's io_context, and the client's end, upgraded.
  std::unique_ptr<websocket::stream<beast::test::stream>> connect(const char* path = "/ws") {
    beast::test::stream server(ioc);
    auto client = std::make_unique<websocket::stream<beast::test::stream>>(ioc);
    client->next_layer().connect(server);
    std::make_shared<Connection<beast::test::stream>>(std::move(server), *shared)->start();
    client->handshake("localhost", path);
    return client;
  }
  static void sendJson(websocket::stream<beast::test::stream>& ws, const json& message) {
    ws.text(true);
    ws.write(net::buffer(message.dump()));
  }
  static json receive(websocket::stream<beast::test::stream>& ws) {
    beast::flat_buffer buffer;
    ws.read(buffer);
    return json::parse(beast::buffers_to_string(buffer.data()));
  }
  /// The next message of `type`, skipping others (joined, presence, ...).
  static json receiveType(websocket::stream<beast::test::stream>& ws, const std::string& type) {
    for (int i = 0; i < 20; ++i) {
      json m = receive(ws);
      if (m["type"] == type) return m;
    }
    ADD_FAILURE() << "no " << type << " message";
    return {};
  }
  json hello(websocket::stream<beast::test::stream>& ws, const std::string& name,
             std::optional<std::string> authorKey = std::nullopt) {
    json m = {{"type", "hello"},
              {"protocol", protocol::kProtocolVersion},
              {"doc", "doc"},
              {"token", record.editToken},
              {"name", name}};
    if (authorKey) m["author_key"] = *authorKey;
    sendJson(ws, m);
    return receiveType(ws, "welcome");
  }

  PaintingQueue queue;
  FrameService frames{queue, {}, FrameService::Threading::Manual};
  std::string dir;
  std::unique_ptr<Store> store;
  std::unique_ptr<Hub> hub;
  DocumentRecord record;
  std::unique_ptr<Shared> shared;
  net::io_context ioc;
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work;
  std::thread io;
};

TEST_F(WsConnectionTest, AHelloIsWelcomedWithAnAuthorKeyThatNamesTheSameAuthorLater) {
  std::string key, id;
  {
    auto ann = connect();
    const json welcome = hello(*ann, "Ann");
    EXPECT_EQ(welcome["role"], "edit");
    ASSERT_TRUE(welcome.contains("author"));
    key = welcome["author"]["key"];
    id = welcome["author"]["id"];
    EXPECT_EQ(id, publicIdOf(key, "a-"));
    ann->close(websocket::close_code::normal);
  }
  auto again = connect();
  const json welcome = hello(*again, "Someone else", key);
  EXPECT_EQ(welcome["author"]["id"], id) << "the key, not the name, is the author";
  auto other = connect();
  EXPECT_NE(hello(*other, "Ann")["author"]["id"], id) << "the same name is another author";
}

TEST_F(WsConnectionTest, BadMessagesAreAnsweredAndTheConnectionGoesOn) {
  auto ws = connect();
  sendJson(*ws, {{"type", "ping"}, {"t", 1}});
  json m = receive(*ws);
  EXPECT_EQ(m["type"], "error");
  EXPECT_EQ(m["code"], "hello-first");
  ws->text(true);
  ws->write(net::buffer(std::string("{not json")));
  EXPECT_EQ(receive(*ws)["code"], "bad-json");
  ws->binary(true);
  ws->write(net::buffer(std::string("\x01\x02", 2)));
  EXPECT_EQ(receive(*ws)["code"], "bad-message");
  hello(*ws, "Ann");
  sendJson(*ws, {{"type", "op"}, {"seq", 4}, {"op", {{"kind", "no-such-op"}}}});
  m = receiveType(*ws, "reject");
  EXPECT_EQ(m["seq"], 4);
  sendJson(*ws, {{"type", "ping"}, {"t", 2}});
  EXPECT_EQ(receiveType(*ws, "pong")["t"], 2) << "still served after each bad message";
}

TEST_F(WsConnectionTest, AnOpIsAckedToItsSenderAndSentToItsPeer) {
  auto ann = connect();
  hello(*ann, "Ann");
  auto bob = connect();
  const json bobWelcome = hello(*bob, "Bob");
  sendJson(*ann, {{"type", "op"},
                  {"seq", 1},
                  {"op", {{"kind", "set-diffuse"}, {"color", {0.5, 0.25, 0.125}}}}});
  const json ack = receiveType(*ann, "ack");
  EXPECT_EQ(ack["seq"], 1);
  EXPECT_EQ(ack["version"], bobWelcome["version"].get<int>() + 1);
  const json op = receiveType(*bob, "op");
  EXPECT_EQ(op["version"], ack["version"]);
  EXPECT_EQ(op["op"]["kind"], "set-diffuse");
  EXPECT_EQ(hub->open("doc").value()->snapshot()->scene.diffuse, (Rgb{0.5, 0.25, 0.125}));
}

TEST_F(WsConnectionTest, ATokenThatOpensNothingIsToldSoAndClosed) {
  auto ws = connect();
  sendJson(*ws, {{"type", "hello"},
                 {"protocol", protocol::kProtocolVersion},
                 {"doc", "doc"},
                 {"token", "not-a-token-of-this-document-at-all"},
                 {"name", "Eve"}});
  const json m = receive(*ws);
  EXPECT_EQ(m["code"], "unauthorized");
  EXPECT_EQ(m["pointer"], "/token");
  beast::flat_buffer buffer;
  beast::error_code ec;
  ws->read(buffer, ec);
  EXPECT_EQ(ec, websocket::error::closed);
  EXPECT_EQ(ws->reason().code, 1008);
}

// docs/protocol.md: a hello is answered by welcome, or by error and close; a hello whose fields
// cannot be read (a token that is not a string) is no exception.
TEST_F(WsConnectionTest, AHelloThatCannotBeReadIsToldSoAndClosed) {
  auto ws = connect();
  sendJson(*ws, {{"type", "hello"},
                 {"protocol", protocol::kProtocolVersion},
                 {"doc", "doc"},
                 {"token", 12345},
                 {"name", "Eve"}});
  const json m = receive(*ws);
  EXPECT_EQ(m["type"], "error");
  EXPECT_EQ(m["code"], "bad-message");
  EXPECT_EQ(m["pointer"], "/token");
  beast::flat_buffer buffer;
  beast::error_code ec;
  ws->read(buffer, ec);
  EXPECT_EQ(ec, websocket::error::closed);
  EXPECT_EQ(ws->reason().code, 1008);
}

// The URL may name the document (a proxy in front of a cluster routes on it); the hello must then
// name the same one. Other paths are refused at the upgrade.
TEST_F(WsConnectionTest, TheUrlMayNameTheDocumentAndTheHelloMustAgree) {
  auto ann = connect("/ws/doc");
  EXPECT_EQ(hello(*ann, "Ann")["role"], "edit");
  auto eve = connect("/ws/other");
  sendJson(*eve, {{"type", "hello"},
                  {"protocol", protocol::kProtocolVersion},
                  {"doc", "doc"},
                  {"token", record.editToken},
                  {"name", "Eve"}});
  const json m = receive(*eve);
  EXPECT_EQ(m["code"], "bad-message");
  EXPECT_EQ(m["pointer"], "/doc");
  {  // a refused hello closes, as every refused hello does
    beast::flat_buffer buffer;
    beast::error_code ec;
    eve->read(buffer, ec);
    EXPECT_EQ(ec, websocket::error::closed);
    EXPECT_EQ(eve->reason().code, 1008);
  }
  for (const char* path : {"/ws/", "/ws/a/b", "/ws/%2e%2e", "/wsdoc", "/api/ws"}) {
    beast::test::stream server(ioc);
    websocket::stream<beast::test::stream> client(ioc);
    client.next_layer().connect(server);
    std::make_shared<Connection<beast::test::stream>>(std::move(server), *shared)->start();
    beast::error_code ec;
    websocket::response_type res;
    client.handshake(res, "localhost", path, ec);
    EXPECT_EQ(ec, websocket::error::upgrade_declined) << path << ": " << ec.message();
  }
}

}  // namespace
}  // namespace glint::server::ws
