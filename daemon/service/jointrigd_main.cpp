// jointrigd: reads the configuration, loads the rig profile, opens (and migrates) the store, and
// wires the lab together: the supervisor's signals, the experiment runner on the real-time
// thread, the recorder, the scheduler, the REST/WebSocket server, the dashboard and the local
// control socket (an e-stop without HTTP). Runs until SIGINT or SIGTERM; SIGUSR1 is an e-stop.
// `--check` prints the effective configuration as JSON and exits. Exit status: 0 success, 2 bad
// configuration, 1 any other failure.

#include <malloc.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <boost/json.hpp>
#include <filesystem>
#include <iostream>
#include <optional>

#include "daemon/acceptance/acceptance_runner.hpp"
#include "daemon/access/control_socket.hpp"
#include "daemon/access/token_store.hpp"
#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_token.hpp"
#include "daemon/config/config.hpp"
#include "daemon/engine/daemon_runner.hpp"
#include "daemon/engine/recorder.hpp"
#include "daemon/scheduler/scheduler.hpp"
#include "daemon/service/lab_service.hpp"
#include "db/database_lock.hpp"
#include "db/store.hpp"
#include "rigs/profile/profile.hpp"
#include "web/api_routes.hpp"
#include "web/server.hpp"
#include "web/web_assets.hpp"

#ifndef JOINTRIG_WEB_DIR
#define JOINTRIG_WEB_DIR "web"
#endif
#ifndef JOINTRIG_RECIPES_DIR
#define JOINTRIG_RECIPES_DIR "rigs/recipes"
#endif
#ifndef JOINTRIG_VERSION
#define JOINTRIG_VERSION "unknown"
#endif

namespace {

boost::json::object to_json(const jointrig::DaemonConfig& c) {
  return {{"source", c.source},
          {"rig", {{"kind", c.rig}, {"profile", c.profile}}},
          {"database", {{"path", c.database_path}}},
          {"http",
           {{"address", c.http_address()},
            {"auth", jointrig::web::auth_mode_name(c.http_auth)},
            {"host_names", boost::json::value_from(c.http_host_names)},
            {"allowed_origins", boost::json::value_from(c.http_allowed_origins)},
            {"max_connections", c.http_max_connections},
            {"max_connections_per_client", c.http_max_connections_per_client},
            {"analysis_concurrency", c.http_analysis_concurrency},
            {"tls_cert", c.http_tls_cert},
            {"tls_key", c.http_tls_key},
            {"insecure_plaintext", c.http_insecure_plaintext}}},
          {"queue", {{"max_queued", c.max_queued}}},
          {"acceptance", {{"recipes", c.acceptance_recipes}}},
          {"control", {{"socket", c.control_socket_path()}}},
          {"realtime",
           {{"priority", c.rt_priority},
            {"cpu", c.rt_cpu},
            {"pace", c.pace == jointrig::Pace::realtime ? "realtime" : "fast"},
            {"setup", c.effective_rt_setup() == jointrig::RtSetup::enforce ? "enforce" : "warn"}}}};
}

// Keeps freed memory in the heap instead of handing it back to the kernel. Under the real-time
// thread's mlockall(MCL_CURRENT | MCL_FUTURE) every new mapping and every growth of a heap is
// faulted in and locked inside the mmap or brk call, which holds the process's mmap lock and,
// called from malloc, the arena's lock: glibc's defaults (blocks above 128 kB mapped afresh, the
// heap trimmed above 128 kB) would do that on every large answer. Measured under the analysis
// flood of scripts/bench-estop (drivability, 8 x 5000 points: its JSON is a 9 MB string, grown
// through 7.5 and 15 MB blocks): with the bounds 4 MB / 8 MB used before, each request mapped
// those blocks afresh, and an mmap took 3 to 25 ms and a brk 1 to 12 ms (perf trace) while an
// I/O thread waited 5 ms on the arena's lock; the HTTP e-stop's p99 was 8 to 12 ms. Blocks up to
// 64 MB now come from the heap and the heap keeps up to 256 MB free, so after the first requests
// nothing is mapped, locked or returned again (no mmap or brk in the same trace; p99 2 to 4 ms).
// The price is locked memory: the heap keeps its peak (the daemon's VmHWM, README).
// glibc gives each thread that allocates an arena of its own (up to 8 per core), and each arena
// keeps its freed memory: with the request lanes, the analysis pool and the store's readers that
// is a dozen arenas, and the daemon's peak resident memory under the bench-daemon load grew from
// 82 MB to 123 MB. Two arenas serve the HTTP side (the real-time thread does not allocate).
void keep_heap() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_ARENA_MAX, 2);
}

}  // namespace

namespace {

int run_daemon(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "token") return jointrig::token_main(argc - 1, argv + 1);
  keep_heap();
  CLI::App app{"jointrigd: the jointrig test-rig daemon"};
  jointrig::DaemonOptions options;
  jointrig::add_daemon_options(app, options);
  bool check = false;
  app.add_flag("--check", check, "Print the effective configuration as JSON and exit");
  std::string web_dir_option;
  auto* web_dir_opt = app.add_option(
      "--web-dir", web_dir_option,
      "Folder with static/ and node_modules/ of the dashboard (default: <exe>/../share/jointrig/"
      "web when installed, else " JOINTRIG_WEB_DIR ")");
  bool no_dashboard = false;
  app.add_flag("--no-dashboard", no_dashboard,
               "Serve the API and the stream only, without the dashboard's files");
  web_dir_opt->excludes("--no-dashboard");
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
  // The dashboard's folder, checked before anything starts: a missing file is refused by name.
  std::filesystem::path web_dir;
  if (!no_dashboard) {
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    web_dir = jointrig::web::resolve_web_dir(
        web_dir_opt->count() > 0 ? std::optional<std::filesystem::path>(web_dir_option)
                                 : std::nullopt,
        ec ? std::filesystem::path() : exe, JOINTRIG_WEB_DIR);
    if (const auto missing = jointrig::web::missing_web_asset(web_dir)) {
      std::cerr << "jointrigd: the dashboard's web folder " << web_dir.string() << " lacks "
                << *missing << " (" << (web_dir / *missing).string()
                << "): give --web-dir the folder with static/ and node_modules/ (cd web && npm "
                   "ci), install with cmake --install, or start with --no-dashboard\n";
      return jointrig::cli::kExitBadInput;
    }
  }

  // The recipes' folder: configured, else installed beside the binary, else the source tree's.
  std::filesystem::path recipes_dir = config.acceptance_recipes;
  if (recipes_dir.empty()) {
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    const auto installed = exe.parent_path().parent_path() / "share" / "jointrig" / "recipes";
    recipes_dir = !ec && std::filesystem::is_directory(installed)
                      ? installed
                      : std::filesystem::path(JOINTRIG_RECIPES_DIR);
  }
  if (!std::filesystem::is_directory(recipes_dir)) {
    std::cerr << "jointrigd: the acceptance recipes' folder " << recipes_dir.string()
              << " is not a directory ([acceptance] recipes or --recipes)\n";
    return jointrig::cli::kExitBadInput;
  }

  try {
    using namespace jointrig;
    // Before any thread exists: every thread but the loop's stays off the loop's CPU.
    if (const auto warning = keep_off_cpu(config.rt_cpu)) spdlog::warn("{}", *warning);
    if (const auto warning = set_thread_stack_size(kDaemonThreadStackBytes)) {
      spdlog::warn("{}", *warning);
    }
    const db::DatabaseLock lock(config.database_path);  // one daemon per database
    db::Store store(config.database_path);
    spdlog::info("jointrigd: rig {} with profile {} (Ts = {} s), database {} (schema {}, {})",
                 config.rig, profile.source, profile.period_s, config.database_path,
                 store.schema_version(), store.journal_mode());

    // Block the stop signals in every thread; the main thread waits for them below.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGUSR1);  // an e-stop: taken by sigwait below, no handler runs
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    web::Broadcaster broadcaster;
    const auto publish = [&broadcaster](const std::string& text) { broadcaster.publish(text); };
    SafetySignals safety;
    DaemonRunner::Options engine;
    engine.profile = profile;
    engine.loop = loop_config(config, profile.period_s);
    engine.software_version = JOINTRIG_VERSION;
    engine.publish = publish;
    engine.rig.kind = config.rig;
    // The in-process CAN emulators answer the loop's SYNC within its period: just below the
    // loop's SCHED_FIFO priority when paced (normal threads starved them under load: the idle
    // emulated rig tripped rig_lost); a fast loop runs at normal priority, and so do they.
    if (config.pace == Pace::realtime)
      engine.rig.emulator_priority = std::max(1, config.rt_priority - 1);
    engine.rt_setup = config.effective_rt_setup();
    DaemonRunner runner(std::move(engine), safety);
    // Acceptance batteries run in the queue like any experiment, on the same loop.
    acceptance::AcceptanceRunner queue_runner(
        store, runner, {profile_text(config.profile), JOINTRIG_VERSION, publish, {}});
    auto telemetry = std::make_unique<TelemetryQueue>();
    Recorder recorder(store, *telemetry);
    recorder.start();
    Scheduler scheduler(store, queue_runner, &recorder, &safety.heartbeat, config.max_queued);
    for (const auto id : scheduler.recovered()) {
      spdlog::warn("jointrigd: experiment {} was running at the last stop: now interrupted", id);
    }
    TokenStore auth(store, config.http_auth);
    if (config.http_auth == web::AuthMode::none) {
      spdlog::warn("jointrigd: http.auth = \"none\": every caller is admin (loopback only)");
    } else if (!auth.tokens_configured()) {
      spdlog::warn(
          "jointrigd: http.auth = \"tokens\" and no token exists: create one with "
          "`jointrigd token create --role admin --name NAME --db {}`",
          config.database_path);
    }
    LabService lab(store, scheduler, runner, auth, JOINTRIG_VERSION, publish);
    AcceptanceService acceptance(store, scheduler, runner.profile(), recipes_dir);
    lab.set_acceptance(&acceptance);
    spdlog::info("jointrigd: acceptance recipes from {}", recipes_dir.string());
    lab.set_token_ops({[&auth] { return boost::json::value(tokens_json(auth.list())); },
                       [&auth](const std::string& name, const std::string& role) {
                         return boost::json::value(to_json(auth.create(name, role)));
                       },
                       [&auth](const std::string& name) {
                         auth.revoke(name);
                         return boost::json::value(revoked_json(name));
                       }});
    web::Router router;
    web::add_api_routes(router, lab);
    web::ServerOptions http;
    http.address = config.http_host;
    http.port = config.http_port;
    http.host_names = config.http_host_names;
    http.allowed_origins = config.http_allowed_origins;
    http.max_connections = config.http_max_connections;
    http.max_connections_per_client = config.http_max_connections_per_client;
    http.analysis_concurrency = config.http_analysis_concurrency;
    http.tls_cert = config.http_tls_cert;
    http.tls_key = config.http_tls_key;
    http.insecure_plaintext = config.http_insecure_plaintext;
    if (no_dashboard) {
      spdlog::info("jointrigd: no dashboard (--no-dashboard): the API and the stream only");
    } else {
      spdlog::info("jointrigd: dashboard from {}", web_dir.string());
      http.static_dir = web_dir / "static";
      http.static_mounts = {{"/vendor/uplot/", web_dir / "node_modules" / "uplot" / "dist"}};
    }
    // The local e-stop: latch first (lock-free), answer once the tick has latched it, then
    // pause the queue (a store write that may fail without changing the answer).
    ControlSocket control(
        config.control_socket_path(),
        {[&runner] {
           const auto trip = runner.estop();
           if (!trip) {
             return std::string(
                 "error the e-stop is latched, but the loop has not confirmed it within 100 ms");
           }
           return "ok tick=" + std::to_string(trip->tick);
         },
         [&lab] { lab.after_estop("control socket"); },
         [&runner, &scheduler] {
           const TripRecord t = runner.safety().trip();
           const bool tripped = runner.tripped();
           return std::string("ok state=") + (tripped ? "tripped" : "ok") + " reason=" +
                  (t.reason != TripReason::none ? to_string(t.reason)
                   : tripped                    ? "estop"
                                                : "none") +
                  " tick=" + (t.reason != TripReason::none ? std::to_string(t.tick) : "none") +
                  " paused=" + (scheduler.paused() ? "true" : "false");
         }});
    web::HttpServer server(http, router, auth, broadcaster);
    server.start();
    scheduler.start();
    spdlog::info("jointrigd: listening on {}://{}:{}/ (dashboard at /)",
                 server.tls() ? "https" : "http", config.http_host, server.port());
    spdlog::info("jointrigd: local e-stop on {} (`jointrig estop`, or SIGUSR1)", control.path());

    int received = 0;
    for (;;) {
      sigwait(&signals, &received);
      if (received != SIGUSR1) break;
      const auto trip = runner.estop();
      spdlog::warn("jointrigd: SIGUSR1: e-stop {}",
                   trip ? "latched at tick " + std::to_string(trip->tick)
                        : std::string("latched; the loop has not confirmed it within 100 ms"));
      lab.after_estop("SIGUSR1");
    }
    spdlog::info("jointrigd: signal {}, stopping", received);
    server.stop();
    scheduler.stop();
    recorder.stop();
  } catch (const std::invalid_argument& e) {
    spdlog::error("jointrigd: {}", e.what());
    return jointrig::cli::kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::error("jointrigd: {}", e.what());
    return jointrig::cli::kExitFailed;
  }
  return jointrig::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // Whatever escapes (a failed allocation while wiring, an error in a log call) ends the process
  // with a message and status 1, never through std::terminate.
  try {
    return run_daemon(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "jointrigd: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "jointrigd: unknown error\n";
  }
  return jointrig::cli::kExitFailed;
}
