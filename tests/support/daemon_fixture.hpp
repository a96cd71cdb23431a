#pragma once
// Fixtures for tests against a real jointrigd (tests/support/daemon_process.hpp), so that each
// integration suite states only what it tests:
//   DaemonTest        a daemon per test, in a directory named after the test; call() parses the
//                     JSON answer and, when the daemon cannot be reached, fails the test with
//                     the daemon's exit status and log;
//   DaemonWithTokens  one daemon for a suite, with a token per role made in its store before it
//                     starts (`--auth tokens` unless the arguments say otherwise).
// Header-only: the suites that use it link the daemon's libraries, test_support does not.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <boost/json.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon/access/token_store.hpp"
#include "db/store.hpp"
#include "tests/support/daemon_process.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig::test {

/// The source tree (the example plans, profiles and README the tests read).
inline std::filesystem::path source_dir() {
  return JOINTRIG_SOURCE_DIR_PATH;
}

/// temp/<prefix>-<pid>-<test name>, emptied: a place that says whose files it holds. A long
/// name is cut to 32 characters and a hash of the whole (the daemon's control socket,
/// <dir>/lab.db.control.sock, must fit a Unix socket path's 107 bytes); a parameterised test's
/// "/" becomes "_".
inline std::filesystem::path test_directory(const std::string& prefix) {
  namespace fs = std::filesystem;
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  if (name.size() > 40) {
    char hash[24];
    std::snprintf(hash, sizeof hash, "-%016zx", std::hash<std::string>{}(name));
    name = name.substr(0, 32) + hash;
  }
  std::replace(name.begin(), name.end(), '/', '_');
  const fs::path dir =
      fs::temp_directory_path() / (prefix + "-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// The answer's body as JSON when it is an object, else as a string (CSV, plain text, empty).
inline boost::json::value json_body(const std::string& body) {
  return body.empty() || body[0] != '{' ? boost::json::value(body) : boost::json::parse(body);
}

/// A jointrigd per test; start() runs it on dir_/lab.db with the given arguments.
class DaemonTest : public ::testing::Test {
 protected:
  explicit DaemonTest(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override { dir_ = test_directory(prefix_); }
  void TearDown() override {
    daemon_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  void start(const std::vector<std::string>& args) {
    daemon_ = std::make_unique<DaemonProcess>(JOINTRIGD_PATH, dir_ / "lab.db", args);
  }

  /// Sends the request (no token); `expect` != 0 checks the status. The body as json_body().
  boost::json::value call(const std::string& method, const std::string& target,
                          const std::string& body = {}, unsigned expect = 0) {
    HttpResult r;
    try {
      r = http_request(daemon_->port(), method, target, body);
    } catch (const std::exception& e) {
      const std::string log = daemon_->log();
      ADD_FAILURE() << method << " " << target << ": " << e.what() << "; jointrigd exit status "
                    << daemon_->stop() << "\n"
                    << log;
      return nullptr;
    }
    if (expect != 0) {
      EXPECT_EQ(r.status, expect) << method << " " << target << ": " << r.body;
    }
    return json_body(r.body);
  }
  std::string status(std::int64_t id) {
    const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
    return e.is_object() ? std::string(e.at("status").as_string()) : "unreachable";
  }
  /// Polls until the experiment leaves queued/running; its status, or "timeout".
  std::string wait_final(std::int64_t id, double timeout_s = 60.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      std::string s = status(id);  // not const: returned by move
      if (s != "queued" && s != "running") return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "timeout";
  }

  std::filesystem::path dir_;
  std::unique_ptr<DaemonProcess> daemon_;

 private:
  std::string prefix_;
};

/// One jointrigd for a suite, with one token per role; made in SetUpTestSuite, deleted in
/// TearDownTestSuite.
class DaemonWithTokens {
 public:
  /// `roles`: "viewer", "operator", "admin" (each gets a token named after it). `args` are
  /// jointrigd's; `--auth tokens` is added unless they have --auth.
  DaemonWithTokens(const std::vector<std::string>& roles, std::vector<std::string> args) {
    const std::string db = dir_.file("lab.db");
    {
      db::Store store(db);
      TokenStore tokens(store);
      for (const auto& role : roles) tokens_[role] = tokens.create(role + "-user", role).token;
    }
    bool has_auth = false;
    for (const auto& a : args) has_auth = has_auth || a == "--auth";
    if (!has_auth) args.insert(args.begin(), {"--auth", "tokens"});
    daemon_ = std::make_unique<DaemonProcess>(JOINTRIGD_PATH, db, args);
  }

  /// The token of `role`; the role must be one of the constructor's.
  [[nodiscard]] const std::string& token(const std::string& role) const { return tokens_.at(role); }
  /// Sends the request with `token` as the bearer (empty: no Authorization header).
  [[nodiscard]] HttpResult call(const std::string& method, const std::string& target,
                                const std::string& body, const std::string& token) const {
    std::map<std::string, std::string> headers;
    if (!token.empty()) headers["Authorization"] = "Bearer " + token;
    return http_request(daemon_->port(), method, target, body, headers);
  }
  [[nodiscard]] unsigned short port() const { return daemon_->port(); }
  [[nodiscard]] DaemonProcess& process() { return *daemon_; }

 private:
  TempDir dir_;
  std::map<std::string, std::string> tokens_;
  std::unique_ptr<DaemonProcess> daemon_;
};

}  // namespace jointrig::test
