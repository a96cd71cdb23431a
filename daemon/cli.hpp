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
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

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
