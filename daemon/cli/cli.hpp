#pragma once
// The `jointrig` command line. Each verb lives in its own cli_<verb>.cpp and registers itself on
// the CLI11 app. Exit status: 0 success, 1 failed experiment or acceptance test, 2 bad input;
// the client verbs add 3 (daemon unreachable) and 4 (refused by the daemon), cli_client.hpp.

#include <CLI/CLI.hpp>
#include <boost/json.hpp>
#include <functional>
#include <string>

#include "rt_core/core/field_error.hpp"

namespace jointrig::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitBadInput = 2;

/// Thrown by a verb for bad input of one of its options: what() is "<field>: <problem>", field()
/// the option, e.g. "--poles". Every error of a verb's input is a FieldError (this, or those of
/// plans, profiles, analysis requests and rt_core's checks); under --json its field() is the
/// error object's "field".
class BadInput : public FieldError {
 public:
  BadInput(const std::string& field, const std::string& problem)
      : FieldError(field, field + ": " + problem) {}
};

/// The option a CLI11 parse error names ("--ken: 1 required ..."), or "": CLI11's errors carry
/// only their message, so this is the one place the field is read out of text.
std::string option_of_parse_error(const std::string& message);

/// Options every verb has.
struct Common {
  bool json = false;
  std::string software_version = "unknown";  ///< of this jointrig, for what it writes
};

/// A verb: registers its options and returns the function that runs it.
using Verb = std::function<int()>;

Verb add_design(CLI::App& app, const Common& common);
Verb add_analyze(CLI::App& app, const Common& common);
Verb add_run(CLI::App& app, const Common& common);
Verb add_accept(CLI::App& app, const Common& common);
// Client verbs against a jointrigd (daemon/cli/cli_client.hpp: options, exit codes 3 and 4).
Verb add_submit(CLI::App& app, const Common& common);
Verb add_status(CLI::App& app, const Common& common);
Verb add_queue(CLI::App& app, const Common& common);
Verb add_cancel(CLI::App& app, const Common& common);
Verb add_abort(CLI::App& app, const Common& common);
Verb add_fetch(CLI::App& app, const Common& common);
Verb add_emulate(CLI::App& app, const Common& common);
Verb add_estop(CLI::App& app, const Common& common);
Verb add_rig(CLI::App& app, const Common& common);

/// Prints a JSON value, pretty-printed, to stdout.
void print_json(const boost::json::value& v);

/// Runs the command line; returns the exit status.
int run(int argc, char** argv, const std::string& software_version = "unknown");

}  // namespace jointrig::cli
