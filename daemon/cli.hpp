#pragma once
// The `jointrig` command line. Each verb lives in its own cli_<verb>.cpp and registers itself on
// the CLI11 app. Exit status: 0 success, 1 failed experiment or acceptance test, 2 bad input.

#include <CLI/CLI.hpp>
#include <boost/json.hpp>
#include <functional>
#include <string>

namespace jointrig::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitBadInput = 2;

/// Thrown by a verb for bad input; the message names the option or field.
class BadInput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;  ///< field() then is what the message starts with
  /// what() is "<field>: <problem>"; field() is e.g. "--poles".
  BadInput(std::string field, const std::string& problem)
      : std::runtime_error(field + ": " + problem), field_(std::move(field)) {}
  [[nodiscard]] const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// The field an error message names: the dotted name it starts with ("controller.poles_rad_s:
/// ..." or "controller.options.g_dm_rad_s must ..."), the option ("--ken: ..."), or "" when the
/// message starts with neither (e.g. a profile path). Under --json the error object's "field".
std::string field_of(const std::string& message);

/// Options every verb has.
struct Common {
  bool json = false;
};

/// A verb: registers its options and returns the function that runs it.
using Verb = std::function<int()>;

Verb add_design(CLI::App& app, const Common& common);
Verb add_analyze(CLI::App& app, const Common& common);
Verb add_run(CLI::App& app, const Common& common);

/// Prints a JSON value, pretty-printed, to stdout.
void print_json(const boost::json::value& v);

/// Runs the command line; returns the exit status.
int run(int argc, char** argv);

}  // namespace jointrig::cli
