#pragma once
// What the client verbs share (submit, status, queue, cancel, abort, fetch, estop): the options
// that say where the daemon is and who calls it, and the one translation of the daemon's answers
// into exit codes and messages.
//
//   --url URL      the daemon (JOINTRIG_URL; default http://127.0.0.1:8080); https uses TLS
//   --token T      bearer token (JOINTRIG_TOKEN)
//   --ca FILE      https: trust the CAs in FILE (PEM) instead of the system's
//   --insecure     https: do not verify the daemon's certificate
//   --timeout S    seconds per connect, read or write (default 30)
//
// Exit codes, beyond cli.hpp's 0 (success), 1 (a failed experiment) and 2 (bad input, also a
// 400 from the daemon, naming the field of its error body, and a 404 for an id that names no
// experiment):
//   3  the daemon is unreachable: no answer at the URL (resolve, connect, TLS, timeout)
//   4  the daemon answered and refused: 401 (no valid token), 403 (the token's role may not),
//      409 (the state does not allow it), 429 (too many failed tokens), 503 (busy), 5xx
// Under --json the error is printed to stdout as {"error": {"code", "message", "field",
// "status"}} (status: the HTTP status, null when unreachable), like every other verb's error.

#include <CLI/CLI.hpp>
#include <boost/json.hpp>
#include <cstdint>
#include <string>

#include "daemon/cli/http_client.hpp"

namespace jointrig::cli {

inline constexpr int kExitUnreachable = 3;
inline constexpr int kExitRefused = 4;

struct ClientArgs {
  std::string url = "http://127.0.0.1:8080";
  std::string token;
  std::string ca;
  bool insecure = false;
  double timeout_s = 30.0;
};

/// Registers --url, --token (with their environment variables), --ca, --insecure, --timeout.
void add_client_options(CLI::App& cmd, ClientArgs& args);

/// A client for the options. Throws FieldError for a bad --url, --ca or --timeout.
client::HttpClient make_client(const ClientArgs& args);

/// The daemon answered with an error status other than 400 and 404: its status and error body.
class Refused : public std::runtime_error {
 public:
  Refused(unsigned status, std::string code, const std::string& message, std::string field);
  [[nodiscard]] unsigned status() const { return status_; }
  [[nodiscard]] const std::string& code() const { return code_; }
  [[nodiscard]] const std::string& field() const { return field_; }

 private:
  unsigned status_;
  std::string code_;
  std::string field_;
};

/// The JSON body of a 2xx answer. Otherwise throws: for 400 a FieldError with the field of the
/// daemon's error body and `context` before its message ("plan p.json: controller.type: ..."),
/// for 404 a FieldError naming `not_found_field` (an id that names nothing is bad input), for
/// any other status Refused with a sentence saying what it means. A 2xx body that is not JSON is
/// Refused too (what answered is not a jointrigd).
boost::json::value expect_json(const client::HttpReply& reply, const std::string& context,
                               const std::string& not_found_field = "id");

/// The same for a reply without a JSON body of interest (a download): throws as above unless
/// its status is 2xx.
void expect_ok(const client::HttpReply& reply, const std::string& context,
               const std::string& not_found_field = "id");

/// An experiment id typed on the command line: a positive integer, else BadInput naming `field`.
std::int64_t parse_id(const std::string& text, const std::string& field = "id");

/// Prints Unreachable or Refused (text on stderr, or the JSON error on stdout) and returns the
/// exit code: kExitUnreachable or kExitRefused.
int report(bool json, const client::Unreachable& e);
int report(bool json, const Refused& e);

/// 0 when an Experiment document says it passed (status completed and, where the daemon gives
/// one, its verdict passed), kExitFailed otherwise (failed, tripped, cancelled, interrupted).
int exit_for_experiment(const boost::json::object& experiment);

/// A JSON value for people: strings as they are, numbers as %.6g, "-" for null or missing.
std::string display(const boost::json::value* v);

/// One line about an Experiment: "#7 step (ttc_mnc): completed".
std::string experiment_line(const boost::json::object& experiment);

}  // namespace jointrig::cli
