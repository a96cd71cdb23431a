#include "web/server.hpp"

#include <openssl/ssl.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "web/http_session.hpp"
#include "web/request_guard.hpp"
#include "web/server_context.hpp"

namespace jointrig::web {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

// accept() failures that last until something else closes a descriptor or frees memory: retry
// after a pause instead of at once (which would spin a core).
bool resource_exhausted(const boost::system::error_code& ec) {
  namespace errc = boost::system::errc;
  return ec == asio::error::no_descriptors || ec == errc::too_many_files_open_in_system ||
         ec == asio::error::no_buffer_space || ec == asio::error::no_memory;
}

// Accepts connections and starts one HttpSession each, on its own strand.
class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(asio::io_context& ioc, const tcp::endpoint& endpoint, const ServerContext& ctx)
      : ioc_(ioc), acceptor_(asio::make_strand(ioc)), retry_(acceptor_.get_executor()), ctx_(ctx) {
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
          self->on_accept(ec, std::move(socket));
        });
  }

  void on_accept(boost::system::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
    if (resource_exhausted(ec)) {
      if (!exhausted_) {
        spdlog::error(
            "http: cannot accept connections: {}; retrying every {} ms (logged once "
            "until it recovers)",
            ec.message(), ctx_.options.accept_retry.count());
      }
      exhausted_ = true;
      retry_.expires_after(ctx_.options.accept_retry);
      retry_.async_wait([self = shared_from_this()](boost::system::error_code wait_ec) {
        if (!wait_ec) self->do_accept();
      });
      return;
    }
    if (!ec) {
      if (exhausted_) spdlog::info("http: accepting connections again");
      exhausted_ = false;
      start_session(std::move(socket));
    }
    do_accept();
  }

  void start_session(tcp::socket socket) {
    boost::system::error_code ec;
    const auto peer = socket.remote_endpoint(ec).address();
    if (ctx_.options.send_buffer_bytes > 0) {
      // Best effort: a socket that refuses keeps the kernel's buffer and is served all the same.
      socket.set_option(asio::socket_base::send_buffer_size(ctx_.options.send_buffer_bytes), ec);
    }
    auto slot = ctx_.connections.acquire(peer);
    if (slot) {
      if (ctx_.tls != nullptr) {
        std::make_shared<HttpSession<TlsStream>>(TlsStream(std::move(socket), *ctx_.tls), ctx_,
                                                 std::move(slot))
            ->run();
      } else {
        std::make_shared<HttpSession<PlainStream>>(PlainStream(std::move(socket)), ctx_,
                                                   std::move(slot))
            ->run();
      }
      return;
    }
    // Over a cap: a short 503 and close. Logged at most once a second, with the count.
    ++refused_;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_refusal_log_ >= std::chrono::seconds(1)) {
      spdlog::warn(
          "http: refused {} connection(s), the latest from {}: the caps are {} in total "
          "and {} per client address",
          refused_, peer.to_string(), ctx_.options.max_connections,
          ctx_.options.max_connections_per_client);
      refused_ = 0;
      last_refusal_log_ = now;
    }
    Response res = error_response(503, "unavailable", "too many connections; try again later");
    res.headers.emplace_back("Retry-After", "1");
    if (ctx_.tls != nullptr) {
      std::make_shared<HttpSession<TlsStream>>(TlsStream(std::move(socket), *ctx_.tls), ctx_,
                                               nullptr)
          ->refuse(std::move(res));
    } else {
      std::make_shared<HttpSession<PlainStream>>(PlainStream(std::move(socket)), ctx_, nullptr)
          ->refuse(std::move(res));
    }
  }

  asio::io_context& ioc_;
  tcp::acceptor acceptor_;
  asio::steady_timer retry_;
  const ServerContext& ctx_;
  bool exhausted_ = false;  // the last accept failed for want of descriptors or memory
  std::size_t refused_ = 0;
  std::chrono::steady_clock::time_point last_refusal_log_{};
};

}  // namespace

namespace {

// Where a group's threads stand against each other for the CPU (Linux schedules threads, so the
// policy and nice value are set per thread id).
enum class Priority {
  normal,  ///< SCHED_OTHER, nice 0: the work threads
  raised,  ///< nice kRaisedNice where permitted (CAP_SYS_NICE or RLIMIT_NICE), else normal
  idle,    ///< SCHED_IDLE (allowed unprivileged), else nice 19: runs on what the others leave
  /// SCHED_FIFO 1 where permitted (below any loop priority, 1..99), else raised: the e-stop's
  /// thread, which sleeps until an e-stop comes and then only latches and answers. It is what
  /// the control socket's thread runs at; at nice -10 the e-stop's own wake-ups under the
  /// analysis flood took up to 10 ms (scripts/bench-estop, 2026-12-22).
  realtime,
};

constexpr int kRaisedNice = -10;

// Sets the calling thread's priority; a warning when it cannot be had (the thread runs on at
// normal priority: the lanes still hold, only the e-stop's latency under load grows).
void apply_priority(const char* group, Priority p) {
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  if (p == Priority::realtime) {
    const sched_param fifo{1};
    if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &fifo) == 0) return;
    p = Priority::raised;
  }
  if (p == Priority::idle) {
    const sched_param param{};
    if (::sched_setscheduler(static_cast<pid_t>(tid), SCHED_IDLE, &param) == 0) return;
    if (::setpriority(PRIO_PROCESS, tid, 19) != 0) {
      spdlog::warn("http: cannot lower the priority of a {} thread: {}", group,
                   std::strerror(errno));
    }
  } else if (p == Priority::raised) {
    if (::setpriority(PRIO_PROCESS, tid, kRaisedNice) != 0) {
      spdlog::warn(
          "http: the {} threads run at normal priority (nice {} needs CAP_SYS_NICE or "
          "RLIMIT_NICE: {})",
          group, kRaisedNice, std::strerror(errno));
    }
  }
}

// One group of threads running an io_context until stop(), each named `thread_name` (as seen in
// /proc/<pid>/task/*/comm and top -H) and at `priority`.
class ThreadGroup {
 public:
  ThreadGroup(const char* name, const char* thread_name, int threads, Priority priority)
      : name_(name),
        thread_name_(thread_name),
        count_(std::max(1, threads)),
        priority_(priority),
        ioc_(count_) {}
  ~ThreadGroup() { stop(); }
  ThreadGroup(const ThreadGroup&) = delete;
  ThreadGroup& operator=(const ThreadGroup&) = delete;

  asio::io_context& context() { return ioc_; }
  void start() {
    for (int i = 0; i < count_; ++i) {
      threads_.emplace_back([this] {
        ::pthread_setname_np(::pthread_self(), thread_name_);
        apply_priority(name_, priority_);
        // A handler's exception must not end the thread (nor the process): log it and go on.
        for (;;) {
          try {
            ioc_.run();
            return;
          } catch (const std::exception& e) {
            spdlog::error("http: a {} handler failed: {}", name_, e.what());
          } catch (...) {
            spdlog::error("http: a {} handler failed with an unknown exception", name_);
          }
        }
      });
    }
  }
  void stop() {
    guard_.reset();
    ioc_.stop();
    for (auto& t : threads_) {
      if (t.joinable()) t.join();
    }
    threads_.clear();
  }

 private:
  const char* name_;
  const char* thread_name_;
  int count_;
  Priority priority_;
  asio::io_context ioc_;
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> guard_{
      ioc_.get_executor()};
  std::vector<std::thread> threads_;
};

// The server's TLS context: TLS 1.2 or newer, the chain and key of the options, checked to match.
// Errors name the field and the file.
asio::ssl::context make_tls_context(const std::filesystem::path& cert,
                                    const std::filesystem::path& key) {
  if (cert.empty()) throw std::runtime_error("http.tls_cert: required with http.tls_key");
  if (key.empty()) throw std::runtime_error("http.tls_key: required with http.tls_cert");
  const auto readable = [](const std::filesystem::path& p, const char* field) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec) || ::access(p.c_str(), R_OK) != 0) {
      throw std::runtime_error(std::string(field) + ": cannot read '" + p.string() + "'" +
                               (std::filesystem::exists(p, ec) ? "" : ": no such file"));
    }
  };
  readable(cert, "http.tls_cert");
  readable(key, "http.tls_key");
  asio::ssl::context ctx(asio::ssl::context::tls_server);
  ctx.set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                  asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                  asio::ssl::context::no_tlsv1_1 | asio::ssl::context::single_dh_use);
  boost::system::error_code ec;
  ctx.use_certificate_chain_file(cert.string(), ec);
  if (ec) {
    throw std::runtime_error("http.tls_cert: '" + cert.string() +
                             "' is not a PEM certificate chain: " + ec.message());
  }
  ctx.use_private_key_file(key.string(), asio::ssl::context::pem, ec);
  if (ec) {
    throw std::runtime_error("http.tls_key: '" + key.string() +
                             "' is not a PEM private key: " + ec.message());
  }
  if (::SSL_CTX_check_private_key(ctx.native_handle()) != 1) {
    throw std::runtime_error("http.tls_key: '" + key.string() +
                             "' is not the key of the certificate '" + cert.string() + "'");
  }
  return ctx;
}

}  // namespace

struct HttpServer::Impl {
  Impl(ServerOptions o, const Router& r, const Authenticator& a, Broadcaster& b)
      : connections(o.max_connections, o.max_connections_per_client),
        auth_throttle({o.auth_failures_allowed, o.auth_failure_window, o.auth_block_initial,
                       o.auth_block_max}),
        ctx{std::move(o), r,  a,  b,  connections, auth_throttle,
            {},           {}, {}, {}, {},          &analysis_in_flight},
        io("I/O", "http-io", ctx.options.threads, Priority::raised),
        work("work", "http-work", ctx.options.work_threads, Priority::normal),
        estop("e-stop", "http-estop", 1, Priority::realtime),
        urgent("urgent", "http-urgent", ctx.options.urgent_threads, Priority::raised),
        analysis("analysis", "http-analysis",
                 static_cast<int>(std::max<std::size_t>(1, ctx.options.analysis_concurrency)),
                 Priority::idle) {
    ctx.work = work.context().get_executor();
    ctx.estop = estop.context().get_executor();
    ctx.urgent = urgent.context().get_executor();
    ctx.analysis = analysis.context().get_executor();
  }
  std::atomic<std::size_t> analysis_in_flight{0};
  ConnectionLimiter connections;
  AuthThrottle auth_throttle;
  ServerContext ctx;
  ThreadGroup io;
  ThreadGroup work;
  ThreadGroup estop;
  ThreadGroup urgent;
  ThreadGroup analysis;
  std::optional<asio::ssl::context> tls;
  std::shared_ptr<Listener> listener;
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
  if (!address.is_loopback() && impl_->ctx.auth.mode() != AuthMode::tokens) {
    throw std::runtime_error("http.auth: refusing to bind " + o.address +
                             " without access tokens; set http.auth = \"tokens\" (and create one "
                             "with `jointrigd token create --role admin`) or bind 127.0.0.1");
  }
  const bool tls = !o.tls_cert.empty() || !o.tls_key.empty();
  if (tls) {
    impl_->tls.emplace(make_tls_context(o.tls_cert, o.tls_key));
    impl_->ctx.tls = &*impl_->tls;
    tls_ = true;
  } else if (!address.is_loopback()) {
    if (!o.insecure_plaintext) {
      throw std::runtime_error(
          "http.tls_cert: refusing to serve " + o.address +
          " in plain HTTP (bearer tokens would cross the network readable); set http.tls_cert "
          "and http.tls_key, or http.insecure_plaintext = true");
    }
    spdlog::warn(
        "http: serving {} in PLAIN HTTP (http.insecure_plaintext = true): bearer tokens and "
        "data cross the network readable",
        o.address);
  }
  impl_->ctx.bound = address;
  try {
    impl_->listener =
        std::make_shared<Listener>(impl_->io.context(), tcp::endpoint(address, o.port), impl_->ctx);
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("http.address: cannot listen on " + o.address + ":" +
                             std::to_string(o.port) + ": " + e.code().message());
  }
  bound_port_ = impl_->listener->port();
  impl_->listener->run();
  impl_->estop.start();
  impl_->urgent.start();
  impl_->work.start();
  impl_->analysis.start();
  impl_->io.start();
}

void HttpServer::stop() {
  if (!impl_) return;
  if (impl_->listener) impl_->listener->stop();
  impl_->io.stop();
  impl_->analysis.stop();
  impl_->work.stop();
  impl_->urgent.stop();
  impl_->estop.stop();
}

}  // namespace jointrig::web
