#include "daemon/config/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <boost/asio/ip/address.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rigs/profile/toml_reader.hpp"
#include "rigs/rig_factory.hpp"

namespace jointrig {

namespace {

void check_rig(const std::string& rig, const std::string& where) {
  const auto kinds = rig_kinds();
  if (std::find(kinds.begin(), kinds.end(), rig) == kinds.end()) {
    std::string known;
    for (const auto& k : kinds) known += (known.empty() ? "" : ", ") + k;
    throw ConfigError(where + ": unknown rig '" + rig + "' (known: " + known + ")");
  }
}

RtSetup parse_rt_setup(const std::string& text, const std::string& where) {
  if (text == "enforce") return RtSetup::enforce;
  if (text == "warn") return RtSetup::warn;
  throw ConfigError(where + ": must be \"enforce\" or \"warn\" (got \"" + text + "\")");
}

Pace parse_pace(const std::string& text, const std::string& where) {
  if (text == "realtime") return Pace::realtime;
  if (text == "fast") return Pace::fast;
  throw ConfigError(where + ": must be \"realtime\" or \"fast\" (got \"" + text + "\")");
}

void check_priority(long long p, const std::string& where) {
  if (p < 1 || p > 99) {
    throw ConfigError(where + ": must be a SCHED_FIFO priority 1..99 (got " + std::to_string(p) +
                      ")");
  }
}

void check_cpu(long long cpu, const std::string& where) {
  if (cpu < -1 || cpu > 1023) {
    throw ConfigError(where + ": must be -1 (no pinning) or a CPU number 0..1023 (got " +
                      std::to_string(cpu) + ")");
  }
}

web::AuthMode parse_auth(const std::string& text, const std::string& where) {
  if (text == "tokens") return web::AuthMode::tokens;
  if (text == "none") return web::AuthMode::none;
  throw ConfigError(where + ": must be \"tokens\" or \"none\" (got \"" + text + "\")");
}

// No authentication is for loopback only; the server checks it again when it binds.
void check_auth_address(const DaemonConfig& c, const std::string& where) {
  if (c.http_auth == web::AuthMode::tokens) return;
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(c.http_host, ec);
  if (!ec && address.is_loopback()) return;
  throw ConfigError(where + ": \"none\" is allowed on a loopback address only (http.address is " +
                    c.http_address() + "); use \"tokens\"");
}

// An array of non-empty strings, or `fallback` when absent.
std::vector<std::string> strings_or(TomlReader& r, const toml::table& root, const std::string& key,
                                    std::vector<std::string> fallback) {
  r.allow_table(key);
  const toml::node* n = root.at_path(key).node();
  if (n == nullptr) return fallback;
  const auto* array = n->as_array();
  if (array == nullptr) r.fail(key, "must be an array of strings");
  std::vector<std::string> out;
  for (const auto& item : *array) {
    const auto* s = item.as_string();
    if (s == nullptr || s->get().empty()) r.fail(key, "must be an array of non-empty strings");
    out.push_back(s->get());
  }
  return out;
}

}  // namespace

std::string DaemonConfig::http_address() const {
  const bool v6 = http_host.find(':') != std::string::npos;
  return (v6 ? "[" + http_host + "]" : http_host) + ":" + std::to_string(http_port);
}

void parse_http_address(const std::string& text, const std::string& field, std::string& host,
                        std::uint16_t& port) {
  const auto bad = [&](const std::string& why) {
    throw ConfigError(field + ": " + why + " (got \"" + text + "\"; expected host:port)");
  };
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) bad("no port");
  std::string h = text.substr(0, colon);
  if (h.front() == '[') {
    if (h.back() != ']' || h.size() < 3) bad("unbalanced brackets");
    h = h.substr(1, h.size() - 2);
  } else if (h.find(':') != std::string::npos) {
    bad("an IPv6 host must be in brackets");
  }
  const std::string p = text.substr(colon + 1);
  if (p.find_first_not_of("0123456789") != std::string::npos || p.size() > 5) bad("bad port");
  const int n = std::stoi(p);
  if (n < 0 || n > 65535) bad("port must be 0..65535 (0: any free port)");
  host = h;
  port = static_cast<std::uint16_t>(n);
}

DaemonConfig parse_config(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source << ":" << e.source().begin.line << ": " << e.description();
    throw ConfigError(msg.str());
  }
  try {
    TomlReader r(root, source);
    DaemonConfig c;
    c.source = source;
    c.rig = r.string_or("rig.kind", c.rig);
    check_rig(c.rig, source + ": rig.kind");
    c.profile = r.string_or("rig.profile", c.profile);
    if (c.profile.empty()) r.fail("rig.profile", "must not be empty");
    c.database_path = r.string_or("database.path", c.database_path);
    if (c.database_path.empty()) r.fail("database.path", "must not be empty");
    parse_http_address(r.string_or("http.address", c.http_address()), source + ": http.address",
                       c.http_host, c.http_port);
    c.http_auth = parse_auth(r.string_or("http.auth", "tokens"), source + ": http.auth");
    c.http_host_names = strings_or(r, root, "http.host_names", {});
    c.http_allowed_origins = strings_or(r, root, "http.allowed_origins", {});
    c.http_max_connections = static_cast<std::size_t>(r.integer_or(
        "http.max_connections", static_cast<long long>(c.http_max_connections), 1, 1000000));
    c.http_max_connections_per_client = static_cast<std::size_t>(
        r.integer_or("http.max_connections_per_client",
                     static_cast<long long>(c.http_max_connections_per_client), 1, 1000000));
    c.http_analysis_concurrency = static_cast<std::size_t>(r.integer_or(
        "http.analysis_concurrency", static_cast<long long>(c.http_analysis_concurrency), 1, 64));
    c.http_tls_cert = r.string_or("http.tls_cert", "");
    c.http_tls_key = r.string_or("http.tls_key", "");
    if (c.http_tls_cert.empty() != c.http_tls_key.empty()) {
      r.fail(c.http_tls_cert.empty() ? "http.tls_cert" : "http.tls_key",
             "is required with " +
                 std::string(c.http_tls_cert.empty() ? "http.tls_key" : "http.tls_cert"));
    }
    c.http_insecure_plaintext = r.boolean_or("http.insecure_plaintext", false);
    check_auth_address(c, source + ": http.auth");
    c.max_queued = static_cast<std::size_t>(
        r.integer_or("queue.max_queued", static_cast<long long>(c.max_queued), 1, 1000000));
    c.control_socket = r.string_or("control.socket", c.control_socket);
    c.acceptance_recipes = r.string_or("acceptance.recipes", c.acceptance_recipes);
    c.rt_priority = static_cast<int>(r.integer_or("realtime.priority", c.rt_priority, 1, 99));
    c.rt_cpu = static_cast<int>(r.integer_or("realtime.cpu", c.rt_cpu, -1, 1023));
    c.pace = parse_pace(r.string_or("realtime.pace", "realtime"), source + ": realtime.pace");
    if (const std::string setup = r.string_or("realtime.setup", ""); !setup.empty()) {
      c.rt_setup = parse_rt_setup(setup, source + ": realtime.setup");
    }
    r.finish();
    return c;
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {  // the reader's errors name file and key
    throw ConfigError(e.what());
  }
}

DaemonConfig load_config(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": config file does not exist");
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw ConfigError(path + ": cannot read");
  return parse_config(text.str(), path);
}

void add_daemon_options(CLI::App& app, DaemonOptions& o) {
  app.add_option("--config", o.config_path, "TOML configuration file");
  app.add_option("--rig", o.rig, "Rig: sim, can (the profile's [can] bus), can-emulated");
  app.add_flag("--emulate", o.emulate,
               "With --rig can: the CAN devices emulated in this process over a socket pair");
  app.add_option("--profile", o.profile, "Rig profile: a builtin name or a file");
  app.add_option("--db", o.database_path, "SQLite database file");
  app.add_option("--http", o.http_address, "HTTP address host:port");
  app.add_option("--auth", o.http_auth, "tokens, or none (loopback only: every caller is admin)");
  app.add_option("--rt-priority", o.rt_priority, "SCHED_FIFO priority of the loop (1..99)");
  app.add_option("--rt-cpu", o.rt_cpu, "CPU to pin the loop to (-1: do not pin)");
  app.add_option("--pace", o.pace, "realtime or fast (simulated rigs)");
  app.add_option("--rt-setup", o.rt_setup,
                 "enforce (refuse to run without SCHED_FIFO, mlockall and pinning; the default "
                 "for hardware rigs) or warn (log and go on; the default for sim)");
  app.add_option("--control-socket", o.control_socket,
                 "Unix socket of the local e-stop (default: <db>.control.sock)");
  app.add_option("--recipes", o.recipes,
                 "Folder of the acceptance recipes (*.toml) (default: <exe>/../share/jointrig/"
                 "recipes when installed, else the source tree's rigs/recipes)");
}

DaemonConfig resolve_config(const DaemonOptions& o) {
  DaemonConfig c = o.config_path.empty() ? DaemonConfig{} : load_config(o.config_path);
  if (o.rig) {
    check_rig(*o.rig, "--rig");
    c.rig = *o.rig;
  }
  if (o.emulate) {
    if (c.rig != "can") throw ConfigError("--emulate: only with --rig can (got '" + c.rig + "')");
    c.rig = "can-emulated";
  }
  if (o.profile) {
    if (o.profile->empty()) throw ConfigError("--profile: must not be empty");
    c.profile = *o.profile;
  }
  if (o.database_path) {
    if (o.database_path->empty()) throw ConfigError("--db: must not be empty");
    c.database_path = *o.database_path;
  }
  if (o.http_address) parse_http_address(*o.http_address, "--http", c.http_host, c.http_port);
  if (o.http_auth) c.http_auth = parse_auth(*o.http_auth, "--auth");
  if (o.http_auth || o.http_address) check_auth_address(c, o.http_auth ? "--auth" : "--http");
  if (o.rt_priority) {
    check_priority(*o.rt_priority, "--rt-priority");
    c.rt_priority = *o.rt_priority;
  }
  if (o.rt_cpu) {
    check_cpu(*o.rt_cpu, "--rt-cpu");
    c.rt_cpu = *o.rt_cpu;
  }
  if (o.pace) c.pace = parse_pace(*o.pace, "--pace");
  if (o.rt_setup) c.rt_setup = parse_rt_setup(*o.rt_setup, "--rt-setup");
  if (o.control_socket) {
    if (o.control_socket->empty()) throw ConfigError("--control-socket: must not be empty");
    c.control_socket = *o.control_socket;
  }
  if (o.recipes) {
    if (o.recipes->empty()) throw ConfigError("--recipes: must not be empty");
    c.acceptance_recipes = *o.recipes;
  }
  return c;
}

LoopConfig loop_config(const DaemonConfig& config, double period_s) {
  LoopConfig l;
  l.period_s = period_s;
  l.paced = config.pace == Pace::realtime;
  l.priority = config.rt_priority;
  l.cpu = config.rt_cpu;
  l.validate();
  return l;
}

}  // namespace jointrig
