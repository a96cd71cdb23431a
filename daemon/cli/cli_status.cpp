// jointrig status
// The daemon's state (GET /api/v1/health): version, rig and profile, the supervisor (ok or the
// latched trip), and the queue. Exits 0 when the daemon answered, whatever its state.

#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_client.hpp"

namespace jointrig::cli {

namespace json = boost::json;

namespace {

void print_text(const json::object& h, const std::string& url) {
  std::cout << "jointrigd " << display(h.if_contains("version")) << " at " << url
            << (h.contains("auth") && h.at("auth").is_bool() && !h.at("auth").as_bool()
                    ? " (no authentication)"
                    : "")
            << "\n";
  std::cout << "rig: " << display(h.if_contains("rig")) << ", profile "
            << display(h.if_contains("profile")) << "\n";
  if (const auto* s = h.if_contains("supervisor"); s != nullptr && s->is_object()) {
    const auto& sup = s->as_object();
    if (display(sup.if_contains("state")) == "ok") {
      std::cout << "supervisor: ok\n";
    } else {
      std::cout << "supervisor: TRIPPED: " << display(sup.if_contains("reason")) << " at tick "
                << display(sup.if_contains("tick")) << " (value "
                << display(sup.if_contains("value")) << "); an admin resets it\n";
    }
  }
  if (const auto* q = h.if_contains("queue"); q != nullptr && q->is_object()) {
    const auto& queue = q->as_object();
    const auto* order = queue.if_contains("order");
    const std::size_t queued = order != nullptr && order->is_array() ? order->as_array().size() : 0;
    std::cout << "queue: " << queued << " queued, running "
              << (queue.contains("running") && !queue.at("running").is_null()
                      ? "#" + display(queue.if_contains("running"))
                      : "nothing");
    if (const auto* p = queue.if_contains("paused"); p != nullptr && p->is_bool() && p->as_bool()) {
      std::cout << ", PAUSED";
      if (const auto* why = queue.if_contains("paused_reason");
          why != nullptr && why->is_string()) {
        std::cout << ": " << why->as_string();
      }
    }
    std::cout << "\n";
  }
}

}  // namespace

Verb add_status(CLI::App& app, const Common& common) {
  auto args = std::make_shared<ClientArgs>();
  auto* cmd = app.add_subcommand("status", "The daemon's state: supervisor, rig and queue");
  add_client_options(*cmd, *args);
  return [args, &common]() {
    client::HttpClient http = make_client(*args);
    const json::value h = expect_json(http.get("/api/v1/health"), "status");
    if (!h.is_object())
      throw Refused(200, "not_health", "status: the answer is not a health document", "");
    if (common.json) {
      print_json(h);
    } else {
      print_text(h.as_object(), http.endpoint().url);
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
