// jointrig queue
// The queue (GET /api/v1/queue): the running experiment and the queued ones in the order they
// will run, each with its type, controller and submitter. --json prints the daemon's Queue
// document as it is.

#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_client.hpp"

namespace jointrig::cli {

namespace json = boost::json;

Verb add_queue(CLI::App& app, const Common& common) {
  auto args = std::make_shared<ClientArgs>();
  auto* cmd = app.add_subcommand("queue", "The running and the queued experiments");
  add_client_options(*cmd, *args);
  return [args, &common]() {
    client::HttpClient http = make_client(*args);
    const json::value q = expect_json(http.get("/api/v1/queue"), "queue");
    if (!q.is_object()) throw Refused(200, "not_queue", "queue: the answer is not a queue", "");
    if (common.json) {
      print_json(q);
      return kExitOk;
    }
    const json::object& queue = q.as_object();
    const auto describe = [&](const json::value& id) {
      std::string context = "experiment " + json::serialize(id);
      const json::value e =
          expect_json(http.get("/api/v1/experiments/" + json::serialize(id)), context);
      if (!e.is_object()) return context;
      return experiment_line(e.as_object()) + ", submitted by " +
             display(e.as_object().if_contains("submitted_by"));
    };
    const auto* running = queue.if_contains("running");
    std::cout << "running: "
              << (running != nullptr && running->is_int64() ? describe(*running) : "nothing")
              << "\n";
    const auto* order = queue.if_contains("order");
    const bool paused =
        queue.contains("paused") && queue.at("paused").is_bool() && queue.at("paused").as_bool();
    const std::size_t n = order != nullptr && order->is_array() ? order->as_array().size() : 0;
    std::cout << "queued: " << n << (paused ? " (PAUSED" : "");
    if (paused) {
      if (const auto* why = queue.if_contains("paused_reason");
          why != nullptr && why->is_string()) {
        std::cout << ": " << why->as_string();
      }
      std::cout << ")";
    }
    std::cout << "\n";
    for (std::size_t i = 0; i < n; ++i) {
      std::cout << "  " << (i + 1) << ". " << describe(order->as_array()[i]) << "\n";
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
