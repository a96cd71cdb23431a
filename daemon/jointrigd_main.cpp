// jointrigd skeleton: reads the configuration, loads the rig profile, opens (and migrates) the
// store, then waits for SIGINT or SIGTERM. The scheduler, the real-time loop and HTTP are wired
// here by the daemon's assembly (to come). `--check` prints the effective configuration as JSON
// and exits. Exit status: 0 success, 2 bad configuration, 1 any other failure.

#include <signal.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <boost/json.hpp>
#include <iostream>

#include "daemon/cli.hpp"
#include "daemon/cli_token.hpp"
#include "daemon/config.hpp"
#include "db/store.hpp"
#include "rigs/profile.hpp"

namespace {

boost::json::object to_json(const jointrig::DaemonConfig& c) {
  return {{"source", c.source},
          {"rig", {{"kind", c.rig}, {"profile", c.profile}}},
          {"database", {{"path", c.database_path}}},
          {"http", {{"address", c.http_address()}}},
          {"realtime",
           {{"priority", c.rt_priority},
            {"cpu", c.rt_cpu},
            {"pace", c.pace == jointrig::Pace::realtime ? "realtime" : "fast"}}}};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "token") return jointrig::token_main(argc - 1, argv + 1);
  CLI::App app{"jointrigd: the jointrig test-rig daemon"};
  jointrig::DaemonOptions options;
  jointrig::add_daemon_options(app, options);
  bool check = false;
  app.add_flag("--check", check, "Print the effective configuration as JSON and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : jointrig::cli::kExitBadInput;
  }

  jointrig::DaemonConfig config;
  jointrig::RigProfile profile;
  try {
    config = jointrig::resolve_config(options);
    profile = jointrig::load_profile(config.profile);
    (void)jointrig::loop_config(config, profile.period_s);
  } catch (const std::invalid_argument& e) {
    std::cerr << "jointrigd: " << e.what() << "\n";
    return jointrig::cli::kExitBadInput;
  }
  if (check) {
    jointrig::cli::print_json(to_json(config));
    return jointrig::cli::kExitOk;
  }

  try {
    jointrig::db::Store store(config.database_path);
    spdlog::info("jointrigd: rig {} with profile {} (Ts = {} s), database {} (schema {}, {})",
                 config.rig, profile.source, profile.period_s, config.database_path,
                 store.schema_version(), store.journal_mode());
    spdlog::info("jointrigd: HTTP will listen on {}", config.http_address());

    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    int received = 0;
    sigwait(&signals, &received);
    spdlog::info("jointrigd: signal {}, stopping", received);
  } catch (const std::exception& e) {
    spdlog::error("jointrigd: {}", e.what());
    return jointrig::cli::kExitFailed;
  }
  return jointrig::cli::kExitOk;
}
