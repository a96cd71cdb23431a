#include "daemon/cli.hpp"

#include <iostream>
#include <map>

#include "daemon/plan.hpp"
#include "web/json_text.hpp"

namespace jointrig::cli {

void print_json(const boost::json::value& v) {
  std::cout << json_text_pretty(v) << "\n";
}

int run(int argc, char** argv) {
  CLI::App app{"jointrig: hardware-in-the-loop test rig for robot joints"};
  app.require_subcommand(1);
  Common common;
  app.add_flag("--json", common.json, "Print JSON");
  app.fallthrough();  // options common to all verbs may also follow the verb (design ... --json)
  std::map<CLI::App*, Verb> verbs;
  auto add = [&](auto adder) {
    const std::size_t before = app.get_subcommands({}).size();
    Verb v = adder(app, common);
    verbs[app.get_subcommands({})[before]] = std::move(v);
  };
  add(add_design);
  add(add_analyze);
  add(add_run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  for (const auto& [sub, verb] : verbs) {
    if (!sub->parsed()) continue;
    try {
      return verb();
    } catch (const PlanError& e) {
      if (common.json) {
        print_json(
            {{"error", {{"code", "bad_input"}, {"message", e.what()}, {"field", e.field()}}}});
      } else {
        std::cerr << "jointrig: " << e.what() << "\n";
      }
      return kExitBadInput;
    } catch (const std::invalid_argument& e) {
      if (common.json) {
        print_json({{"error", {{"code", "bad_input"}, {"message", e.what()}}}});
      } else {
        std::cerr << "jointrig: " << e.what() << "\n";
      }
      return kExitBadInput;
    } catch (const BadInput& e) {
      if (common.json) {
        print_json({{"error", {{"code", "bad_input"}, {"message", e.what()}}}});
      } else {
        std::cerr << "jointrig: " << e.what() << "\n";
      }
      return kExitBadInput;
    }
  }
  return kExitBadInput;
}

}  // namespace jointrig::cli
