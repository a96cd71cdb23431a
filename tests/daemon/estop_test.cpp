// The local e-stop end to end: a real jointrigd, its control socket, SIGUSR1, and `jointrig
// estop` over the socket and over HTTP.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <boost/json.hpp>
#include <chrono>
#include <filesystem>
#include <thread>

#include "daemon/access/control_socket.hpp"
#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_process.hpp"
#include "tests/support/http_client.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;
using test::DaemonProcess;

class LocalEstopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Short: a Unix socket path holds at most 107 bytes.
    dir_ = fs::path("/tmp") /
           ("estop-" + std::to_string(::getpid()) + "-" + std::to_string(++serial_));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    daemon_.reset();
    fs::remove_all(dir_);
  }
  void start(std::vector<std::string> args = {}) {
    args.insert(args.begin(), {"--pace", "realtime"});
    daemon_ = std::make_unique<DaemonProcess>(JOINTRIGD_PATH, db(), args);
  }
  [[nodiscard]] fs::path db() const { return dir_ / "lab.db"; }
  [[nodiscard]] std::string socket() const { return db().string() + ".control.sock"; }
  json::object supervisor() {
    const auto r = test::http_request(daemon_->port(), "GET", "/api/v1/rig");
    EXPECT_EQ(r.status, 200u) << r.body;
    return json::parse(r.body).at("supervisor").as_object();
  }
  bool paused() {
    const auto r = test::http_request(daemon_->port(), "GET", "/api/v1/queue");
    return json::parse(r.body).at("paused").as_bool();
  }
  // Polls `done` for up to 10 s.
  template <typename F>
  static bool eventually(F done) {
    for (int i = 0; i < 1000; ++i) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  static test::CliResult cli(const std::string& args) {
    return test::run_command(std::string(JOINTRIG_CLI_PATH) + " " + args + " 2>&1");
  }

  static inline int serial_ = 0;
  fs::path dir_;
  std::unique_ptr<DaemonProcess> daemon_;
};

TEST_F(LocalEstopTest, EstopOverTheSocketAnswersTheTickThatLatchedIt) {
  start();
  struct stat st {};
  ASSERT_EQ(::stat(socket().c_str(), &st), 0) << daemon_->log();
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(control_request(socket(), "status").rfind("ok state=ok reason=none tick=none", 0), 0u);

  const auto r = cli("estop --json --socket " + socket());
  ASSERT_EQ(r.status, 0) << r.out << daemon_->log();
  const auto doc = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(doc.at("delivered").as_bool(), true);
  const auto sup = supervisor();
  EXPECT_EQ(sup.at("state").as_string(), "tripped");
  EXPECT_EQ(sup.at("reason").as_string(), "estop");
  // The tick the socket answered is the one the loop recorded.
  EXPECT_EQ(sup.at("tick").as_int64(), doc.at("tick").as_int64());
  EXPECT_TRUE(eventually([&] { return paused(); }));
  EXPECT_EQ(control_request(socket(), "status"),
            "ok state=tripped reason=estop tick=" + std::to_string(doc.at("tick").as_int64()) +
                " paused=true");
}

TEST_F(LocalEstopTest, TheDefaultSocketBesideTheDatabaseIsUsedWithoutOptions) {
  start();
  const auto r = cli("estop --db " + db().string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("e-stop latched at tick"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("via socket " + socket()), std::string::npos) << r.out;
  EXPECT_EQ(supervisor().at("reason").as_string(), "estop");
}

TEST_F(LocalEstopTest, EstopOverHttpConfirmsTheLatch) {
  start();
  const auto r = cli("estop --url http://127.0.0.1:" + std::to_string(daemon_->port()));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("e-stop latched at tick"), std::string::npos) << r.out;
  EXPECT_EQ(supervisor().at("reason").as_string(), "estop");
}

TEST_F(LocalEstopTest, AnUndeliveredEstopIsLoudAndFails) {
  auto r = cli("estop --socket " + (dir_ / "nobody.sock").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("THE E-STOP WAS NOT DELIVERED"), std::string::npos) << r.out;
  // Nothing listens on port 1.
  r = cli("estop --url http://127.0.0.1:1");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("THE E-STOP WAS NOT DELIVERED"), std::string::npos) << r.out;
  // A token-mode daemon refuses an anonymous e-stop: not delivered either.
  start({"--auth", "tokens"});
  r = cli("estop --url http://127.0.0.1:" + std::to_string(daemon_->port()));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("answered 401"), std::string::npos) << r.out;
  EXPECT_EQ(control_request(socket(), "status").rfind("ok state=ok ", 0), 0u);  // not tripped
}

TEST_F(LocalEstopTest, Sigusr1IsAnEstop) {
  start();
  ASSERT_EQ(::kill(daemon_->pid(), SIGUSR1), 0);
  EXPECT_TRUE(eventually([&] {
    const auto sup = supervisor();
    return sup.at("reason") == "estop" && sup.at("tick").is_number();
  }));
  EXPECT_TRUE(eventually([&] { return paused(); }));
}

TEST_F(LocalEstopTest, UnknownCommandsAreAnsweredWithAnError) {
  start();
  EXPECT_EQ(control_request(socket(), "stop\x01please"),
            "error unknown command 'stop?please' (known: estop, status)");
  EXPECT_EQ(supervisor().at("state").as_string(), "ok");
}

TEST_F(LocalEstopTest, TheSocketIsRemovedOnExitAndALiveOneIsNotTaken) {
  start();
  ASSERT_TRUE(fs::exists(socket()));
  // Another daemon on another database, pointed at this daemon's socket, refuses to start.
  const auto second =
      test::run_command("timeout -s KILL 20 " + std::string(JOINTRIGD_PATH) + " --db " +
                        (dir_ / "other.db").string() +
                        " --http 127.0.0.1:0 --auth none --no-dashboard --control-socket " +
                        socket() + " 2>&1 < /dev/null");
  EXPECT_EQ(second.status, 1) << second.out;
  EXPECT_NE(second.out.find("control socket " + socket() + ": another live daemon listens on it"),
            std::string::npos)
      << second.out;
  EXPECT_EQ(control_request(socket(), "status").rfind("ok ", 0), 0u);  // still the first's
  EXPECT_EQ(daemon_->stop(), 0);
  EXPECT_FALSE(fs::exists(socket()));
}

TEST_F(LocalEstopTest, ASocketLeftByAKilledDaemonIsReplaced) {
  start();
  daemon_->kill();
  ASSERT_TRUE(fs::exists(socket()));  // SIGKILL leaves the file
  start();
  EXPECT_NE(daemon_->log().find("replacing the socket file a stopped daemon left"),
            std::string::npos);
  EXPECT_EQ(cli("estop --socket " + socket()).status, 0);
}

}  // namespace
}  // namespace jointrig
