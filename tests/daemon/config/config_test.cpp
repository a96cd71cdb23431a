#include "daemon/config/config.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsAreTheDesignedOnes) {
  const DaemonConfig c = resolve_config({});
  EXPECT_EQ(c.rig, "sim");
  EXPECT_EQ(c.profile, "default");
  EXPECT_EQ(c.database_path, "./jointrig.db");
  EXPECT_EQ(c.http_address(), "127.0.0.1:8080");
  EXPECT_EQ(c.rt_priority, 80);
  EXPECT_EQ(c.rt_cpu, -1);
  EXPECT_EQ(c.pace, Pace::realtime);
  EXPECT_EQ(parse_config("", "empty.toml").http_port, 8080);
}

TEST(Config, ParsesEveryKey) {
  const DaemonConfig c = parse_config(R"(
[rig]
kind = "sim"
profile = "printed"
[database]
path = "/var/lib/jointrig/lab.db"
[http]
address = "[::1]:9090"
[realtime]
priority = 90
cpu = 1
pace = "fast"
)",
                                      "lab.toml");
  EXPECT_EQ(c.source, "lab.toml");
  EXPECT_EQ(c.profile, "printed");
  EXPECT_EQ(c.database_path, "/var/lib/jointrig/lab.db");
  EXPECT_EQ(c.http_host, "::1");
  EXPECT_EQ(c.http_port, 9090);
  EXPECT_EQ(c.http_address(), "[::1]:9090");
  EXPECT_EQ(c.rt_priority, 90);
  EXPECT_EQ(c.rt_cpu, 1);
  EXPECT_EQ(c.pace, Pace::fast);
  const LoopConfig l = loop_config(c, 125e-6);
  EXPECT_FALSE(l.paced);
  EXPECT_EQ(l.priority, 90);
  EXPECT_EQ(l.cpu, 1);
  EXPECT_EQ(l.period_s, 125e-6);
}

TEST(Config, UnknownKeyIsAnErrorNamingItAndTheFile) {
  const std::string e = error_of([] { parse_config("[realtime]\ncpuu = 1\n", "lab.toml"); });
  EXPECT_NE(e.find("lab.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("realtime.cpuu"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  const std::string t = error_of([] { parse_config("[web]\nport = 1\n", "lab.toml"); });
  EXPECT_NE(t.find("web.port"), std::string::npos) << t;
}

TEST(Config, BadValuesNameTheKey) {
  struct Case {
    const char* text;
    const char* key;
  };
  const Case cases[] = {
      {"[realtime]\npriority = 0\n", "realtime.priority"},
      {"[realtime]\npriority = 80.5\n", "realtime.priority"},
      {"[realtime]\ncpu = -2\n", "realtime.cpu"},
      {"[realtime]\npace = \"slow\"\n", "realtime.pace"},
      {"[http]\naddress = \"localhost\"\n", "http.address"},
      {"[http]\naddress = \"127.0.0.1:70000\"\n", "http.address"},
      {"[http]\naddress = \"::1:8080\"\n", "http.address"},
      {"[rig]\nkind = \"ethercat\"\n", "rig.kind"},
      {"[rig]\nprofile = 3\n", "rig.profile"},
      {"[database]\npath = \"\"\n", "database.path"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of([&] { parse_config(c.text, "x.toml"); });
    EXPECT_NE(e.find(c.key), std::string::npos) << c.text << " -> " << e;
  }
  const std::string syntax = error_of([] { parse_config("[rig\n", "x.toml"); });
  EXPECT_NE(syntax.find("x.toml:1"), std::string::npos) << syntax;
}

TEST(Config, CommandLineOverridesTheFile) {
  test::TempDir dir;
  const std::string path = dir.file("jointrigd.toml");
  std::ofstream(path) << "[database]\npath = \"file.db\"\n[realtime]\npriority = 70\ncpu = 1\n";
  CLI::App app;
  DaemonOptions o;
  add_daemon_options(app, o);
  const std::string config_arg = "--config=" + path;
  const char* argv[] = {"jointrigd", config_arg.c_str(), "--db", "cli.db", "--rt-priority",
                        "95",        "--pace",           "fast", "--http", "0.0.0.0:8081"};
  app.parse(static_cast<int>(std::size(argv)), const_cast<char**>(argv));
  const DaemonConfig c = resolve_config(o);
  EXPECT_EQ(c.database_path, "cli.db");  // option beats file
  EXPECT_EQ(c.rt_priority, 95);
  EXPECT_EQ(c.rt_cpu, 1);  // from the file
  EXPECT_EQ(c.pace, Pace::fast);
  EXPECT_EQ(c.http_address(), "0.0.0.0:8081");
  EXPECT_EQ(c.source, path);
}

TEST(Config, BadOptionsAndMissingFileAreNamed) {
  DaemonOptions o;
  o.rt_priority = 100;
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--rt-priority"), std::string::npos);
  o = {};
  o.http_address = "nope";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--http"), std::string::npos);
  o = {};
  o.pace = "warp";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--pace"), std::string::npos);
  o = {};
  o.config_path = "/nonexistent/jointrigd.toml";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("/nonexistent/jointrigd.toml"),
            std::string::npos);
}

TEST(Config, QueueCap) {
  EXPECT_EQ(resolve_config({}).max_queued, 1000u);
  EXPECT_EQ(parse_config("[queue]\nmax_queued = 25\n", "lab.toml").max_queued, 25u);
}

// The acceptance recipes' folder: [acceptance] recipes, --recipes over it; "" is the default.
TEST(Config, AcceptanceRecipesFolder) {
  EXPECT_EQ(resolve_config({}).acceptance_recipes, "");
  EXPECT_EQ(
      parse_config("[acceptance]\nrecipes = \"/srv/recipes\"\n", "lab.toml").acceptance_recipes,
      "/srv/recipes");
  EXPECT_NE(error_of([] {
              (void)parse_config("[acceptance]\nrecipes = 3\n", "lab.toml");
            }).find("acceptance.recipes"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              (void)parse_config("[acceptance]\nrecipe = \"x\"\n", "lab.toml");
            }).find("acceptance.recipe"),
            std::string::npos);
  DaemonOptions o;
  o.recipes = "/opt/r";
  EXPECT_EQ(resolve_config(o).acceptance_recipes, "/opt/r");
  o.recipes = "";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--recipes"), std::string::npos);
}

TEST(Config, HttpSecurityKeys) {
  EXPECT_EQ(resolve_config({}).http_auth, web::AuthMode::tokens);  // secure by default
  const DaemonConfig c = parse_config(R"(
[http]
address = "127.0.0.1:8080"
auth = "none"
host_names = ["rig-3.lab.example", "rig-3"]
allowed_origins = ["https://portal.lab.example"]
max_connections = 64
max_connections_per_client = 4
)",
                                      "lab.toml");
  EXPECT_EQ(c.http_auth, web::AuthMode::none);
  EXPECT_EQ(c.http_host_names, (std::vector<std::string>{"rig-3.lab.example", "rig-3"}));
  EXPECT_EQ(c.http_allowed_origins, (std::vector<std::string>{"https://portal.lab.example"}));
  EXPECT_EQ(c.http_max_connections, 64u);
  EXPECT_EQ(c.http_max_connections_per_client, 4u);
  struct Case {
    const char* text;
    const char* key;
  };
  const Case cases[] = {
      {"[http]\nauth = \"off\"\n", "http.auth"},
      {"[http]\naddress = \"0.0.0.0:8080\"\nauth = \"none\"\n", "http.auth"},
      {"[http]\nhost_names = \"rig\"\n", "http.host_names"},
      {"[http]\nallowed_origins = [1]\n", "http.allowed_origins"},
      {"[http]\nmax_connections = 0\n", "http.max_connections"},
      {"[queue]\nmax_queued = 0\n", "queue.max_queued"},
      {"[queue]\nmax_queued = \"many\"\n", "queue.max_queued"},
      {"[queue]\nmax_length = 10\n", "queue.max_length"},
  };
  for (const auto& k : cases) {
    const std::string e = error_of([&] { parse_config(k.text, "x.toml"); });
    EXPECT_NE(e.find(k.key), std::string::npos) << k.text << " -> " << e;
  }
  DaemonOptions o;
  o.http_address = "0.0.0.0:8080";
  o.http_auth = "none";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--auth"), std::string::npos);
  o.http_auth = "sometimes";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--auth"), std::string::npos);
}

}  // namespace
}  // namespace jointrig

namespace jointrig {
namespace {

TEST(Config, RealTimeSetupIsEnforcedForHardwareRigsAndWarnsForTheSimulatedOne) {
  DaemonConfig c;
  EXPECT_EQ(c.effective_rt_setup(), RtSetup::warn);  // rig "sim"
  c.rig = "can";
  EXPECT_EQ(c.effective_rt_setup(), RtSetup::enforce);
  c.rt_setup = RtSetup::warn;
  EXPECT_EQ(c.effective_rt_setup(), RtSetup::warn);
  const DaemonConfig f = parse_config("[realtime]\nsetup = \"enforce\"\n", "lab.toml");
  EXPECT_EQ(f.effective_rt_setup(), RtSetup::enforce);
  EXPECT_NE(error_of([] {
              (void)parse_config("[realtime]\nsetup = \"maybe\"\n", "lab.toml");
            }).find("lab.toml: realtime.setup"),
            std::string::npos);
  DaemonOptions o;
  o.rt_setup = "sometimes";
  EXPECT_NE(error_of([&] { resolve_config(o); }).find("--rt-setup"), std::string::npos);
  o.rt_setup = "enforce";
  EXPECT_EQ(resolve_config(o).effective_rt_setup(), RtSetup::enforce);
}

TEST(Config, AnUnknownRigKindNamesTheKnownOnes) {
  DaemonOptions o;
  o.rig = "warp-drive";
  const std::string e = error_of([&] { resolve_config(o); });
  EXPECT_NE(e.find("--rig: unknown rig 'warp-drive'"), std::string::npos) << e;
  EXPECT_NE(e.find("sim"), std::string::npos) << e;
}

}  // namespace
}  // namespace jointrig
