// The WebSocket endpoint on Boost.Beast: the acceptor and the I/O threads. A connection's own
// life (handshake, hello, messages, writes) is ws_connection.h.
#include "glint/server/ws_server.h"

#include <thread>
#include <vector>

#include "unexpected.h"
#include "ws_connection.h"

namespace glint::server {

namespace {
namespace beast = boost::beast;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using ws::kSendBufferBytes;
using ws::Shared;
}  // namespace

struct WsServer::Impl {
  // Declared first so it is destroyed last: connections still held by the io_context's handlers
  // refer to it when the io_context destroys them.
  std::unique_ptr<Shared> shared;
  net::io_context ioc;
  tcp::acceptor acceptor{ioc};
  std::vector<std::thread> threads;
  int port = 0;
  bool stopped = false;

  void accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket s) {
      if (ec) {
        if (ec == net::error::operation_aborted) return;
      } else {
        beast::error_code ignored;
        s.set_option(tcp::no_delay(true), ignored);
        // A fixed send buffer (the kernel's autotuning grows one only for writers that fill
        // it, and these never do: see Connection::pump).
        s.set_option(net::socket_base::send_buffer_size(kSendBufferBytes), ignored);
        std::make_shared<ws::Connection<beast::tcp_stream>>(std::move(s), *shared)->start();
      }
      accept();
    });
  }
};

WsServer::WsServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WsServer::~WsServer() {
  stop();
}

Result<std::unique_ptr<WsServer>> WsServer::start(Hub& hub, FrameService& frames,
                                                  WsServerOptions options) {
  auto impl = std::make_unique<Impl>();
  beast::error_code ec;
  const net::ip::address address = net::ip::make_address(options.host, ec);
  if (ec) return Problem{"/host", "not an IP address: " + options.host};
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(options.port));
  impl->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor.bind(endpoint, ec);
  if (!ec) impl->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec)
    return Problem{"/ws-port", "cannot listen on " + options.host + ":" +
                                   std::to_string(options.port) + ": " + ec.message()};
  impl->port = impl->acceptor.local_endpoint().port();
  const int threads = std::max(1, options.threads);
  impl->shared.reset(new Shared{hub, frames, std::move(options)});
  impl->accept();
  for (int i = 0; i < threads; ++i)
    impl->threads.emplace_back([io = &impl->ioc] {
      // An exception out of a handler unwinds run(); log it and go on serving the others.
      for (;;) {
        try {
          io->run();
          return;
        } catch (...) {
          logUnexpected("a WebSocket thread");
        }
      }
    });
  return std::unique_ptr<WsServer>(new WsServer(std::move(impl)));
}

int WsServer::port() const {
  return impl_->port;
}

void WsServer::stop() {
  if (impl_->stopped) return;
  impl_->stopped = true;
  net::post(impl_->ioc, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
  });
  impl_->ioc.stop();
  for (std::thread& t : impl_->threads) t.join();
}

}  // namespace glint::server
