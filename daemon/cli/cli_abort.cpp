// jointrig abort [ID]
// Aborts the running experiment (POST /api/v1/experiments/{id}/abort): the one given, or
// without ID whichever runs now (GET /api/v1/queue). Prints {"aborted": Experiment}, or
// {"aborted": null} and exit 0 when nothing runs. Aborting an experiment that is not running is
// the daemon's 409 (exit 4). The queue goes on with the next experiment; to stop the rig at
// once, use e-stop.

#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_client.hpp"

namespace jointrig::cli {

namespace json = boost::json;

namespace {

struct AbortArgs {
  ClientArgs client;
  std::string id;
};

}  // namespace

Verb add_abort(CLI::App& app, const Common& common) {
  auto args = std::make_shared<AbortArgs>();
  auto* cmd = app.add_subcommand("abort", "Abort the running experiment");
  cmd->add_option("id", args->id, "Experiment id (default: the running one)");
  add_client_options(*cmd, args->client);
  return [args, &common]() {
    std::int64_t id = args->id.empty() ? 0 : parse_id(args->id);
    client::HttpClient http = make_client(args->client);
    if (id == 0) {
      const json::value q = expect_json(http.get("/api/v1/queue"), "abort");
      const json::value* running = q.is_object() ? q.as_object().if_contains("running") : nullptr;
      if (running == nullptr || !running->is_int64()) {
        if (common.json) {
          print_json({{"aborted", nullptr}});
        } else {
          std::cout << "nothing is running: nothing to abort\n";
        }
        return kExitOk;
      }
      id = running->as_int64();
    }
    const std::string context = "abort experiment " + std::to_string(id);
    const json::value e =
        expect_json(http.post("/api/v1/experiments/" + std::to_string(id) + "/abort"), context);
    if (common.json) {
      print_json({{"aborted", e}});
    } else {
      std::cout << "aborted experiment "
                << (e.is_object() ? experiment_line(e.as_object()) : std::to_string(id)) << "\n";
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
