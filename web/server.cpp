#include "web/server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <stdexcept>

#include "web/http_session.hpp"
#include "web/server_context.hpp"

namespace jointrig::web {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

// Accepts connections and starts one HttpSession each, on its own strand.
class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(asio::io_context& ioc, tcp::endpoint endpoint, const ServerContext& ctx)
      : ioc_(ioc), acceptor_(asio::make_strand(ioc)), ctx_(ctx) {
    acceptor_.open(endpoint.protocol());
    acceptor_.set_option(asio::socket_base::reuse_address(true));
    acceptor_.bind(endpoint);
    acceptor_.listen(asio::socket_base::max_listen_connections);
  }
  void run() { do_accept(); }
  void stop() {
    boost::system::error_code ec;
    acceptor_.close(ec);
  }
  [[nodiscard]] std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

 private:
  void do_accept() {
    acceptor_.async_accept(
        asio::make_strand(ioc_),
        [self = shared_from_this()](boost::system::error_code ec, tcp::socket socket) {
          if (ec) {
            if (ec == asio::error::operation_aborted) return;
          } else {
            std::make_shared<HttpSession>(std::move(socket), self->ctx_)->run();
          }
          self->do_accept();
        });
  }

  asio::io_context& ioc_;
  tcp::acceptor acceptor_;
  const ServerContext& ctx_;
};

}  // namespace

struct HttpServer::Impl {
  Impl(ServerOptions o, const Router& r, const Authenticator& a, Broadcaster& b)
      : ctx{std::move(o), r, a, b}, ioc(ctx.options.threads) {}
  ServerContext ctx;
  asio::io_context ioc;
  std::shared_ptr<Listener> listener;
  std::vector<std::thread> threads;
};

HttpServer::HttpServer(ServerOptions options, const Router& router, const Authenticator& auth,
                       Broadcaster& broadcaster)
    : impl_(std::make_unique<Impl>(std::move(options), router, auth, broadcaster)) {}

HttpServer::~HttpServer() {
  stop();
}

void HttpServer::start() {
  const auto& o = impl_->ctx.options;
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(o.address, ec);
  if (ec) throw std::runtime_error("http.address: '" + o.address + "' is not an IP address");
  if (!address.is_loopback() && !impl_->ctx.auth.tokens_configured()) {
    throw std::runtime_error("http.address: refusing to bind " + o.address +
                             " without access tokens; create one with "
                             "`jointrigd token create --role admin` or bind 127.0.0.1");
  }
  try {
    impl_->listener =
        std::make_shared<Listener>(impl_->ioc, tcp::endpoint(address, o.port), impl_->ctx);
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("http.address: cannot listen on " + o.address + ":" +
                             std::to_string(o.port) + ": " + e.code().message());
  }
  bound_port_ = impl_->listener->port();
  impl_->listener->run();
  for (int i = 0; i < std::max(1, o.threads); ++i) {
    impl_->threads.emplace_back([this] { impl_->ioc.run(); });
  }
}

void HttpServer::stop() {
  if (!impl_) return;
  if (impl_->listener) impl_->listener->stop();
  impl_->ioc.stop();
  for (auto& t : impl_->threads) {
    if (t.joinable()) t.join();
  }
  impl_->threads.clear();
}

}  // namespace jointrig::web
