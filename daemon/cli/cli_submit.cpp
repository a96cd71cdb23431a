// jointrig submit PLAN.json [--wait] [--poll S]
// Queues a plan on the daemon (POST /api/v1/experiments) and prints the queued experiment. With
// --wait, follows it until it has ended (GET /api/v1/experiments/{id}), prints the final
// document and exits by its verdict, as `jointrig run` does: 0 passed, 1 failed, tripped,
// cancelled or interrupted. A plan the daemon rejects exits 2 naming the field.

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_client.hpp"

namespace jointrig::cli {

namespace json = boost::json;

namespace {

struct SubmitArgs {
  ClientArgs client;
  std::string plan;
  bool wait = false;
  double poll_s = 0.2;
};

bool is_final(const json::object& e) {
  const auto* s = e.if_contains("status");
  return s != nullptr && s->is_string() && s->as_string() != "queued" &&
         s->as_string() != "running";
}

// The end of an experiment, for people: its line, why it did not pass, its trip and metrics.
void print_result(const json::object& e) {
  const bool passed = exit_for_experiment(e) == kExitOk;
  std::cout << "experiment " << experiment_line(e) << ", " << (passed ? "PASSED" : "FAILED")
            << "\n";
  if (const auto* v = e.if_contains("verdict"); v != nullptr && v->is_object()) {
    if (const auto* r = v->as_object().if_contains("reasons"); r != nullptr && r->is_array()) {
      for (const auto& reason : r->as_array()) std::cout << "  - " << display(&reason) << "\n";
    }
  }
  if (const auto* error = e.if_contains("error"); error != nullptr && error->is_string()) {
    std::cout << "  error: " << error->as_string() << "\n";
  }
  if (const auto* trip = e.if_contains("trip"); trip != nullptr && trip->is_object()) {
    std::cout << "  trip: " << display(trip->as_object().if_contains("reason")) << " at tick "
              << display(trip->as_object().if_contains("tick")) << " (value "
              << display(trip->as_object().if_contains("value")) << ")\n";
  }
  if (const auto* m = e.if_contains("metrics"); m != nullptr && m->is_object()) {
    for (const auto& [k, v] : m->as_object()) {
      if (v.is_array() || v.is_object() || k == "type") continue;  // spectra, points: --json
      std::cout << "  " << k << " = " << display(&v) << "\n";
    }
  }
}

}  // namespace

Verb add_submit(CLI::App& app, const Common& common) {
  auto args = std::make_shared<SubmitArgs>();
  auto* cmd = app.add_subcommand("submit", "Queue an experiment plan on the daemon");
  cmd->add_option("plan", args->plan, "Experiment plan (JSON)")->required();
  cmd->add_flag("--wait", args->wait, "Wait for the experiment's end; exit by its verdict");
  cmd->add_option("--poll", args->poll_s, "Seconds between status requests with --wait")
      ->capture_default_str();
  add_client_options(*cmd, args->client);
  return [args, &common]() {
    if (!(args->poll_s >= 0.01 && args->poll_s <= 60.0)) {
      throw BadInput("--poll", "must be in [0.01, 60] seconds");
    }
    std::ifstream in(args->plan);
    if (!in) throw FieldError("plan", args->plan + ": cannot read the plan");
    std::stringstream text;
    text << in.rdbuf();
    boost::system::error_code ec;
    const json::value plan = json::parse(text.str(), ec);
    if (ec) throw FieldError("plan", args->plan + ": not valid JSON (" + ec.message() + ")");

    client::HttpClient http = make_client(args->client);
    const json::value queued =
        expect_json(http.post("/api/v1/experiments", json::serialize(plan)), "plan " + args->plan);
    if (!queued.is_object() || !queued.as_object().contains("id")) {
      throw Refused(201, "not_experiment", "the daemon's answer is not an experiment", "");
    }
    json::object e = queued.as_object();
    if (!args->wait) {
      if (common.json) {
        print_json(e);
      } else {
        std::cout << "submitted experiment " << experiment_line(e);
        if (const auto* p = e.if_contains("queue_position"); p != nullptr && p->is_int64()) {
          std::cout << " (queue position " << p->as_int64() << ")";
        }
        std::cout << "\n";
      }
      return kExitOk;
    }
    const std::string target = "/api/v1/experiments/" + display(e.if_contains("id"));
    const std::string context = "experiment " + display(e.if_contains("id"));
    std::string last_status;
    bool told_paused = false;
    while (!is_final(e)) {
      const std::string status = display(e.if_contains("status"));
      if (status != last_status) {
        std::cerr << "jointrig: " << context << " is " << status << "\n";
        last_status = status;
      }
      if (status == "queued" && !told_paused) {  // a paused queue would make this wait forever
        const json::value q = expect_json(http.get("/api/v1/queue"), "queue");
        const auto* paused = q.is_object() ? q.as_object().if_contains("paused") : nullptr;
        if (paused != nullptr && paused->is_bool() && paused->as_bool()) {
          const auto* why = q.as_object().if_contains("paused_reason");
          std::cerr << "jointrig: the queue is paused"
                    << (why != nullptr && why->is_string() ? ": " + display(why) : std::string())
                    << "; waiting until it is resumed\n";
          told_paused = true;
        }
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(args->poll_s));
      const json::value v = expect_json(http.get(target), context);
      if (!v.is_object() || !v.as_object().contains("status")) {
        throw Refused(200, "not_experiment", context + ": the answer is not an experiment", "");
      }
      e = v.as_object();
    }
    if (common.json) {
      print_json(e);
    } else {
      print_result(e);
    }
    return exit_for_experiment(e);
  };
}

}  // namespace jointrig::cli
