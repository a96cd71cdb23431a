#include "daemon/cli.hpp"

#include <iostream>
#include <map>

#include "daemon/plan.hpp"

namespace jointrig::cli {

namespace {

void pretty(std::ostream& os, const boost::json::value& v, int indent) {
  const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
  const std::string inner(static_cast<std::size_t>(indent + 1) * 2, ' ');
  if (const auto* o = v.if_object()) {
    if (o->empty()) {
      os << "{}";
      return;
    }
    os << "{\n";
    bool first = true;
    for (const auto& [k, x] : *o) {
      os << (first ? "" : ",\n") << inner << boost::json::serialize(boost::json::string(k)) << ": ";
      pretty(os, x, indent + 1);
      first = false;
    }
    os << "\n" << pad << "}";
  } else if (const auto* a = v.if_array()) {
    os << "[";
    bool first = true;
    for (const auto& x : *a) {
      os << (first ? "" : ", ");
      pretty(os, x, indent + 1);
      first = false;
    }
    os << "]";
  } else {
    os << boost::json::serialize(v);
  }
}

}  // namespace

void print_json(const boost::json::value& v) {
  pretty(std::cout, v, 0);
  std::cout << "\n";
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
