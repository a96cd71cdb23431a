#pragma once
// jointrigd's configuration: a strict TOML file (every key checked; an unknown key is an error
// that names it and the file), then command-line options on top.
//
//   [rig]
//   kind = "sim"                 # the simulated rig (SocketCAN to come)
//   profile = "default"          # a builtin profile name or a profile file
//   [database]
//   path = "./jointrig.db"
//   [http]
//   address = "127.0.0.1:8080"   # host:port ([v6]:port for IPv6)
//   auth = "tokens"              # or "none": every caller is admin (loopback addresses only).
//                                # Fixed at start: with zero tokens nobody has rights until
//                                # `jointrigd token create` makes one.
//   host_names = []              # names accepted in the Host header besides the address's IP
//                                # literal (and "localhost" on loopback): against DNS rebinding
//   allowed_origins = []         # origins ("https://lab.example") besides the server's own that
//                                # may send mutating requests and open the stream
//   max_connections = 256        # open connections in total (WebSockets included)
//   max_connections_per_client = 32   # open connections per client IP address
//   analysis_concurrency = 2     # analysis requests computed at once; one more is answered 503
//                                # with Retry-After (the e-stop never waits for them)
//   tls_cert = ""                # PEM certificate chain: with tls_key, HTTPS and WSS only
//   tls_key = ""                 # PEM private key of tls_cert (both checked at start)
//   insecure_plaintext = false   # true: plain HTTP on a non-loopback address (tokens cross
//                                # the network readable; a warning at start). Without TLS such
//                                # an address is refused.
//   [control]
//   socket = ""                  # the local e-stop's Unix socket; "" = "<database>.control.sock"
//   [queue]
//   max_queued = 1000            # experiments queued at most; a submit beyond is refused 409
//                                # (queue_full). Running and finished ones do not count.
//   [acceptance]
//   recipes = ""                 # the folder of acceptance recipes (*.toml) that POST
//                                # /api/v1/acceptance names; "" = <exe>/../share/jointrig/recipes
//                                # when installed, else the source tree's rigs/recipes
//   [realtime]
//   priority = 80                # SCHED_FIFO priority 1..99
//   cpu = -1                     # CPU to pin the loop to; -1 = do not pin
//   pace = "realtime"            # or "fast" (simulated rigs only: as fast as possible)
//   setup = "warn"               # or "enforce": refuse to run when SCHED_FIFO, mlockall or
//                                # pinning fail; the default is "enforce" for every rig but
//                                # the simulated one ("warn": log and go on)
//
// Every key is optional; the defaults are the ones above.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rt_core/core/field_error.hpp"
#include "rt_core/loop/rt_thread.hpp"
#include "web/auth.hpp"

namespace jointrig {

/// Invalid configuration; what() names the source and the key (or the option), field() the key
/// where one is at fault.
class ConfigError : public FieldError {
 public:
  explicit ConfigError(const std::string& message, std::string field = {})
      : FieldError(std::move(field), message) {}
};

enum class Pace { realtime, fast };
/// What the daemon does when the real-time setup (SCHED_FIFO, mlockall, pinning) fails.
enum class RtSetup { enforce, warn };

struct DaemonConfig {
  std::string source = "defaults";  ///< the file it came from, if any
  std::string rig = "sim";
  std::string profile = "default";
  std::string database_path = "./jointrig.db";
  std::string http_host = "127.0.0.1";
  std::uint16_t http_port = 8080;
  web::AuthMode http_auth = web::AuthMode::tokens;
  std::vector<std::string> http_host_names;
  std::vector<std::string> http_allowed_origins;
  std::size_t http_max_connections = 256;
  std::size_t http_max_connections_per_client = 32;
  std::size_t max_queued = 1000;  ///< [queue] max_queued (Scheduler::kDefaultMaxQueued)
  std::size_t http_analysis_concurrency = 2;
  std::string http_tls_cert, http_tls_key;  ///< empty: plain HTTP
  bool http_insecure_plaintext = false;
  std::string control_socket;      ///< empty: beside the database (control_socket_path())
  std::string acceptance_recipes;  ///< [acceptance] recipes; empty: the default folder
  int rt_priority = 80;
  int rt_cpu = -1;
  Pace pace = Pace::realtime;
  std::optional<RtSetup> rt_setup;  ///< unset: enforce for hardware rigs, warn for "sim"

  /// The effective real-time setup rule.
  [[nodiscard]] RtSetup effective_rt_setup() const {
    return rt_setup.value_or(rig == "sim" ? RtSetup::warn : RtSetup::enforce);
  }
  /// The control socket's path: the configured one, or "<database>.control.sock".
  [[nodiscard]] std::string control_socket_path() const {
    return control_socket.empty() ? database_path + ".control.sock" : control_socket;
  }
  /// "host:port" ("[host]:port" when the host is IPv6).
  [[nodiscard]] std::string http_address() const;
};

/// Parses config text; `source` names it in errors.
DaemonConfig parse_config(const std::string& toml_text, const std::string& source);
/// Reads and parses a config file.
DaemonConfig load_config(const std::string& path);

/// Parses "host:port" / "[v6]:port"; `field` names it in errors.
void parse_http_address(const std::string& text, const std::string& field, std::string& host,
                        std::uint16_t& port);

/// The command-line options of jointrigd; each one, when given, overrides the file.
struct DaemonOptions {
  std::string config_path;
  std::optional<std::string> rig, profile, database_path, http_address, http_auth, pace, rt_setup,
      control_socket;
  std::optional<int> rt_priority, rt_cpu;
  std::optional<std::string> recipes;  ///< --recipes DIR
  /// --emulate: with --rig can, the device emulators in this process over a socket pair
  /// (rig kind "can-emulated", rigs/can/can_emulator.hpp).
  bool emulate = false;
};

/// Registers --config, --rig, --profile, --db, --http, --auth, --rt-priority, --rt-cpu, --pace,
/// --rt-setup, --emulate, --control-socket, --recipes.
void add_daemon_options(CLI::App& app, DaemonOptions& options);
/// The file (if --config was given) with the options applied. Throws ConfigError, also for
/// http.auth = "none" on an address that is not loopback.
DaemonConfig resolve_config(const DaemonOptions& options);

/// The real-time loop's settings for a rig running at `period_s`.
LoopConfig loop_config(const DaemonConfig& config, double period_s);

}  // namespace jointrig
