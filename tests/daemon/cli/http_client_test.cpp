// daemon/http_client: URLs, and HTTPS against a TLS server of the test's own (a certificate made
// with the openssl command for 127.0.0.1): the peer is verified by default, against --ca FILE,
// and a certificate that is not trusted or does not name the host is refused (exit 3);
// --insecure skips the check.

#include "daemon/cli/http_client.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>
#include <filesystem>
#include <string>
#include <thread>

#include "rt_core/core/field_error.hpp"
#include "tests/daemon/cli/run_cli.hpp"

namespace jointrig {
namespace {

namespace fs = std::filesystem;
namespace net = boost::asio;
namespace ssl = net::ssl;
namespace http = boost::beast::http;
using tcp = net::ip::tcp;

TEST(HttpClientEndpoint, ParsesHostPortAndBasePath) {
  const auto e = client::parse_endpoint("http://[::1]:9000/lab/");
  EXPECT_FALSE(e.tls);
  EXPECT_EQ(e.host, "::1");
  EXPECT_EQ(e.port, "9000");
  EXPECT_EQ(e.host_header, "[::1]:9000");
  EXPECT_EQ(e.base_path, "/lab");
  const auto s = client::parse_endpoint("https://rig-3.lab.example");
  EXPECT_TRUE(s.tls);
  EXPECT_EQ(s.port, "443");
  EXPECT_EQ(s.base_path, "");
  EXPECT_EQ(client::parse_endpoint("http://127.0.0.1").port, "80");
}

TEST(HttpClientEndpoint, RefusesWhatIsNotADaemonUrlNamingTheOption) {
  for (const char* bad : {"127.0.0.1:8080", "ftp://127.0.0.1", "http://", "http://u:p@host",
                          "http://host/?q=1", "http://host:0", "http://host:99999"}) {
    try {
      (void)client::parse_endpoint(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), "--url") << bad;
    } catch (const std::exception& e) {
      ADD_FAILURE() << bad << ": " << e.what();
    }
  }
}

// Serves `connections` TLS connections on 127.0.0.1 with one fixed health document each.
class TlsServer {
 public:
  TlsServer(const fs::path& cert, const fs::path& key, int connections)
      : ctx_(ssl::context::tls_server), acceptor_(ioc_, {net::ip::make_address("127.0.0.1"), 0}) {
    ctx_.use_certificate_chain_file(cert.string());
    ctx_.use_private_key_file(key.string(), ssl::context::pem);
    port_ = acceptor_.local_endpoint().port();
    thread_ = std::thread([this, connections] {
      for (int i = 0; i < connections; ++i) serve_one();
      done_ = true;
    });
  }
  ~TlsServer() {
    // Connections the client never made: plain ones unblock the accept loop.
    while (!done_) {
      boost::system::error_code ec;
      tcp::socket s(ioc_);
      s.connect({net::ip::make_address("127.0.0.1"), port_}, ec);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    thread_.join();
  }
  TlsServer(const TlsServer&) = delete;
  TlsServer& operator=(const TlsServer&) = delete;
  [[nodiscard]] unsigned short port() const { return port_; }

 private:
  void serve_one() {
    boost::system::error_code ec;
    tcp::socket socket(ioc_);
    acceptor_.accept(socket, ec);
    if (ec) return;
    ssl::stream<tcp::socket> stream(std::move(socket), ctx_);
    stream.handshake(ssl::stream_base::server, ec);
    if (ec) return;  // the client refused the certificate
    boost::beast::flat_buffer buffer;
    http::request<http::string_body> req;
    http::read(stream, buffer, req, ec);
    if (ec) return;
    http::response<http::string_body> res{http::status::ok, 11};
    res.set(http::field::content_type, "application/json");
    res.body() = R"({"status":"ok","version":"tls-test","auth":true,"rig":"sim",)"
                 R"("profile":"tls","supervisor":{"state":"ok"},)"
                 R"("queue":{"paused":false,"running":null,"order":[]}})";
    res.keep_alive(false);
    res.prepare_payload();
    http::write(stream, res, ec);
    stream.shutdown(ec);
  }

  net::io_context ioc_;
  ssl::context ctx_;
  tcp::acceptor acceptor_;
  unsigned short port_ = 0;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

class HttpClientTls : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("jointrig-tls-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    make_cert("ip", "subjectAltName=IP:127.0.0.1");
    make_cert("other", "subjectAltName=DNS:other.example");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void make_cert(const std::string& name, const std::string& san) {
    const auto r = test::run_command(
        "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
        "-subj /CN=jointrig-test -addext " +
        san + " -keyout " + (dir_ / (name + ".key")).string() + " -out " +
        (dir_ / (name + ".pem")).string() + " 2>&1");
    ASSERT_EQ(r.status, 0) << r.out;
  }
  test::CliResult status(const TlsServer& server, const std::string& options) {
    return test::run_command(std::string(JOINTRIG_CLI_PATH) +
                             " status --json --url https://127.0.0.1:" +
                             std::to_string(server.port()) + " " + options + " 2>/dev/null");
  }
  static std::string error_of(const test::CliResult& r) {
    const auto v = boost::json::parse(r.out);
    return std::string(v.at("error").at("code").as_string()) + ": " +
           std::string(v.at("error").at("message").as_string());
  }
  fs::path dir_;
};

TEST_F(HttpClientTls, VerifiesTheDaemonsCertificateAgainstTheGivenCa) {
  {
    TlsServer server(dir_ / "ip.pem", dir_ / "ip.key", 1);
    const auto r = status(server, "--ca " + (dir_ / "ip.pem").string());
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_EQ(boost::json::parse(r.out).at("version").as_string(), "tls-test");
  }
  {  // Not signed by a CA the client trusts (the system's): refused, exit 3, saying how to fix.
    TlsServer server(dir_ / "ip.pem", dir_ / "ip.key", 1);
    const auto r = status(server, "");
    EXPECT_EQ(r.status, 3) << r.out;
    const std::string e = error_of(r);
    EXPECT_NE(e.find("unreachable: "), std::string::npos) << e;
    EXPECT_NE(e.find("certificate"), std::string::npos) << e;
    EXPECT_NE(e.find("--ca FILE"), std::string::npos) << e;
  }
  {  // Trusted, but it names another host.
    TlsServer server(dir_ / "other.pem", dir_ / "other.key", 1);
    const auto r = status(server, "--ca " + (dir_ / "other.pem").string());
    EXPECT_EQ(r.status, 3) << r.out;
    EXPECT_NE(error_of(r).find("certificate"), std::string::npos) << r.out;
  }
  {  // --insecure: no check.
    TlsServer server(dir_ / "other.pem", dir_ / "other.key", 1);
    const auto r = status(server, "--insecure");
    EXPECT_EQ(r.status, 0) << r.out;
  }
  // A CA file that is not there is bad input.
  const auto missing = test::run_command(std::string(JOINTRIG_CLI_PATH) +
                                         " status --json --url https://127.0.0.1:1 --ca " +
                                         (dir_ / "none.pem").string() + " 2>/dev/null");
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(boost::json::parse(missing.out).at("error").at("field").as_string(), "--ca");
}

}  // namespace
}  // namespace jointrig
