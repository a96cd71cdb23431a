// jointrig cancel ID
// Cancels a queued experiment (POST /api/v1/experiments/{id}/cancel) and prints it. An id that
// names no experiment exits 2; a running one (abort it instead) or one that has ended is the
// daemon's 409 (exit 4).

#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_client.hpp"

namespace jointrig::cli {

namespace json = boost::json;

namespace {

struct CancelArgs {
  ClientArgs client;
  std::string id;
};

}  // namespace

Verb add_cancel(CLI::App& app, const Common& common) {
  auto args = std::make_shared<CancelArgs>();
  auto* cmd = app.add_subcommand("cancel", "Cancel a queued experiment");
  cmd->add_option("id", args->id, "Experiment id")->required();
  add_client_options(*cmd, args->client);
  return [args, &common]() {
    const std::int64_t id = parse_id(args->id);
    client::HttpClient http = make_client(args->client);
    const std::string context = "cancel experiment " + std::to_string(id);
    const json::value e =
        expect_json(http.post("/api/v1/experiments/" + std::to_string(id) + "/cancel"), context);
    if (common.json) {
      print_json(e);
    } else {
      std::cout << "cancelled experiment "
                << (e.is_object() ? experiment_line(e.as_object()) : std::to_string(id)) << "\n";
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
