#include "daemon/cli/cli.hpp"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <map>
#include <string_view>

#include "daemon/cli/cli_client.hpp"
#include "rigs/profile/profile.hpp"
#include "web/json_text.hpp"

namespace jointrig::cli {

namespace {

// {"error": {"code": "bad_input", "message": ..., "field": ...}} (field only when known), or the
// message on stderr.
int bad_input(bool json, const std::string& message, const std::string& field) {
  if (json) {
    boost::json::object error = {{"code", "bad_input"}, {"message", message}};
    if (!field.empty()) error["field"] = field;
    print_json({{"error", error}});
  } else {
    std::cerr << "jointrig: " << message << "\n";
  }
  return kExitBadInput;
}

}  // namespace

std::string option_of_parse_error(const std::string& message) {
  const std::size_t end = message.find_first_of(": ");
  if (end == std::string::npos || end == 0) return "";
  std::string head = message.substr(0, end);
  const bool option = head.rfind("--", 0) == 0 && head.size() > 2;
  const bool dotted = head.find('.') != std::string::npos;
  if (!option && !dotted) return "";
  for (const char c : head.substr(option ? 2 : 0)) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_' && c != '.' && c != '-') {
      return "";
    }
  }
  return head;
}

void print_json(const boost::json::value& v) {
  std::cout << json_text_pretty(v) << "\n";
}

int run(int argc, char** argv, const std::string& software_version) {
  CLI::App app{"jointrig: hardware-in-the-loop test rig for robot joints"};
  app.require_subcommand(1);
  Common common;
  common.software_version = software_version;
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
  add(add_accept);
  add(add_submit);
  add(add_status);
  add(add_queue);
  add(add_cancel);
  add(add_abort);
  add(add_fetch);
  add(add_emulate);
  add(add_estop);
  add(add_rig);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // --json may not be parsed yet when the error is raised; look for it in argv.
    const bool json = std::any_of(argv + 1, argv + argc,
                                  [](const char* a) { return std::string_view(a) == "--json"; });
    if (!json) {
      app.exit(e);
      return kExitBadInput;
    }
    return bad_input(true, e.what(), option_of_parse_error(e.what()));
  }
  for (const auto& [sub, verb] : verbs) {
    if (!sub->parsed()) continue;
    try {
      return verb();
    } catch (const client::Unreachable& e) {  // the client verbs (cli_client.hpp)
      return report(common.json, e);
    } catch (const Refused& e) {
      return report(common.json, e);
    } catch (const ProfileError& e) {  // every verb loads its profile from --profile
      return bad_input(common.json, e.what(), "--profile");
    } catch (const FieldError& e) {
      return bad_input(common.json, e.what(), e.field());
    } catch (const std::invalid_argument& e) {  // no single field at fault
      return bad_input(common.json, e.what(), {});
    }
  }
  return kExitBadInput;
}

}  // namespace jointrig::cli
