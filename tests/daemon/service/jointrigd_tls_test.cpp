// jointrigd over TLS (issue 12): a certificate for 127.0.0.1 made with the openssl command,
// [http] tls_cert and tls_key in a config file, then curl against the daemon: HTTPS verified with
// --cacert (and refused without it), the WebSocket upgrade over TLS, a plain HTTP request to the
// TLS port answered with nothing HTTP. A non-loopback address without TLS is refused unless
// http.insecure_plaintext says otherwise; the TLS fields' errors name the field and the file.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_process.hpp"

namespace jointrig {
namespace {

namespace fs = std::filesystem;
using test::DaemonProcess;
using test::run_command;

class JointrigdTlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointrigd-tls-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    daemon_.reset();
    fs::remove_all(dir_);
  }
  // cert.pem and key.pem for IP 127.0.0.1 (as tests/daemon/cli/http_client_test.cpp).
  void make_cert() {
    const auto r = run_command(
        "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
        "-subj /CN=jointrig-test -addext subjectAltName=IP:127.0.0.1 -keyout " +
        key().string() + " -out " + cert().string() + " 2>&1");
    ASSERT_EQ(r.status, 0) << r.out;
  }
  [[nodiscard]] fs::path cert() const { return dir_ / "cert.pem"; }
  [[nodiscard]] fs::path key() const { return dir_ / "key.pem"; }
  // A config file with `http` lines in its [http] section; returns its path.
  fs::path config(const std::string& http) {
    fs::path p = dir_ / "jointrigd.toml";
    std::ofstream(p) << "[http]\n" << http;
    return p;
  }
  std::string tls_lines() const {
    return "tls_cert = \"" + cert().string() + "\"\ntls_key = \"" + key().string() + "\"\n";
  }
  // jointrigd with `args`, stopped by `timeout` after `seconds` (exit 124 if it was still up).
  test::CliResult run_daemon(const std::string& args, int seconds) {
    return run_command("timeout " + std::to_string(seconds) + " " + JOINTRIGD_PATH + " --db " +
                       (dir_ / "lab.db").string() + " --pace fast " + args + " 2>&1");
  }
  std::string url(const std::string& scheme, const std::string& path) const {
    return scheme + "://127.0.0.1:" + std::to_string(daemon_->port()) + path;
  }

  fs::path dir_;
  std::unique_ptr<DaemonProcess> daemon_;
};

TEST_F(JointrigdTlsTest, ServesHttpsAndWssWithTheConfiguredCertificate) {
  make_cert();
  daemon_ = std::make_unique<DaemonProcess>(
      JOINTRIGD_PATH, dir_ / "lab.db",
      std::vector<std::string>{"--pace", "fast", "--config", config(tls_lines()).string()});
  EXPECT_NE(daemon_->log().find("listening on https://127.0.0.1:"), std::string::npos)
      << daemon_->log();

  // Verified against the test's CA (the self-signed certificate itself).
  const auto ok = run_command("curl -sS -m 20 --cacert " + cert().string() +
                              " -w '\\n%{http_code}' " + url("https", "/api/v1/health"));
  ASSERT_EQ(ok.status, 0) << ok.out;
  EXPECT_NE(ok.out.find("\"status\":\"ok\""), std::string::npos) << ok.out;
  EXPECT_EQ(ok.out.substr(ok.out.rfind('\n') + 1), "200") << ok.out;

  // A same-origin mutating request: the own origin is https:// + Host.
  const std::string origin = "https://127.0.0.1:" + std::to_string(daemon_->port());
  const auto same = run_command("curl -sS -m 20 -o /dev/null -w '%{http_code}' -X POST --cacert " +
                                cert().string() + " -H 'Origin: " + origin + "' " +
                                url("https", "/api/v1/queue/pause"));
  EXPECT_EQ(same.out, "200") << same.out;

  // Not trusted without it: curl exits 60 (peer certificate cannot be authenticated).
  const auto untrusted =
      run_command("curl -sS -m 20 -o /dev/null " + url("https", "/api/v1/health") + " 2>&1");
  EXPECT_EQ(untrusted.status, 60) << untrusted.out;

  // The stream's upgrade over TLS: 101, then curl times out reading the frames (exit 28).
  const auto ws = run_command(
      "curl -sS -i -N -m 3 --http1.1 --cacert " + cert().string() +
      " -H 'Connection: Upgrade' -H 'Upgrade: websocket' -H 'Sec-WebSocket-Version: 13' "
      "-H 'Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==' " +
      url("https", "/api/v1/stream") + " 2>/dev/null");
  EXPECT_NE(ws.out.find("HTTP/1.1 101"), std::string::npos) << ws.out;

  // Plain HTTP to the TLS port: the handshake fails and no HTTP answer comes back (curl: 52
  // empty reply, or 56 connection reset).
  const auto plain = run_command("curl -sS -m 20 -i " + url("http", "/api/v1/health") + " 2>&1");
  EXPECT_TRUE(plain.status == 52 || plain.status == 56) << plain.status << ": " << plain.out;
  EXPECT_EQ(plain.out.find("HTTP/1"), std::string::npos) << plain.out;

  // ... and the daemon still serves HTTPS afterwards.
  EXPECT_EQ(run_command("curl -sS -m 20 -o /dev/null --cacert " + cert().string() + " " +
                        url("https", "/api/v1/health"))
                .status,
            0);
}

TEST_F(JointrigdTlsTest, ANonLoopbackAddressWithoutTlsIsRefusedAtStart) {
  const auto r = run_daemon("--http 0.0.0.0:0 --auth tokens", 30);
  EXPECT_NE(r.status, 0) << r.out;
  EXPECT_NE(r.status, 124) << "it served 0.0.0.0 in plain HTTP:\n" << r.out;
  EXPECT_NE(r.out.find("http.tls_cert"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("insecure_plaintext"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("listening on"), std::string::npos) << r.out;
}

TEST_F(JointrigdTlsTest, InsecurePlaintextServesANonLoopbackAddressWithAWarning) {
  const auto r = run_daemon(
      "--http 0.0.0.0:0 --auth tokens --config " + config("insecure_plaintext = true\n").string(),
      5);
  EXPECT_EQ(r.status, 124) << "it did not keep running:\n" << r.out;
  EXPECT_NE(r.out.find("PLAIN HTTP (http.insecure_plaintext = true)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("listening on http://0.0.0.0:"), std::string::npos) << r.out;
}

TEST_F(JointrigdTlsTest, TlsFieldErrorsNameTheFieldAndTheFile) {
  make_cert();
  const std::string missing = (dir_ / "missing.pem").string();
  // A certificate that does not exist.
  auto r = run_daemon(
      "--http 127.0.0.1:0 --config " +
          config("tls_cert = \"" + missing + "\"\ntls_key = \"" + key().string() + "\"\n").string(),
      30);
  EXPECT_NE(r.status, 0) << r.out;
  EXPECT_NE(r.status, 124) << r.out;
  EXPECT_NE(r.out.find("http.tls_cert: cannot read '" + missing + "': no such file"),
            std::string::npos)
      << r.out;
  // A key that is not a key (the certificate given twice).
  r = run_daemon(
      "--http 127.0.0.1:0 --config " +
          config("tls_cert = \"" + cert().string() + "\"\ntls_key = \"" + cert().string() + "\"\n")
              .string(),
      30);
  EXPECT_NE(r.status, 124) << r.out;
  EXPECT_NE(r.out.find("http.tls_key: '" + cert().string() + "' is not a PEM private key"),
            std::string::npos)
      << r.out;
  // One without the other: the config check names the missing field.
  r = run_daemon("--check --config " + config("tls_cert = \"" + cert().string() + "\"\n").string(),
                 30);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("http.tls_key"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace jointrig
