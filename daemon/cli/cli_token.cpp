#include "daemon/cli/cli_token.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iomanip>
#include <iostream>

#include "daemon/access/token_store.hpp"
#include "daemon/cli/cli.hpp"
#include "daemon/config/config.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"

namespace jointrig {

namespace {

int report(bool json, const char* code, const std::string& message, int status) {
  if (json) {
    cli::print_json({{"error", {{"code", code}, {"message", message}}}});
  } else {
    std::cerr << "jointrigd token: " << message << "\n";
  }
  return status;
}

void print_list(const std::vector<db::TokenRecord>& tokens) {
  if (tokens.empty()) {
    std::cout << "no tokens\n";
    return;
  }
  std::cout << std::left << std::setw(24) << "NAME" << std::setw(10) << "ROLE" << std::setw(26)
            << "CREATED"
            << "REVOKED\n";
  for (const auto& t : tokens) {
    std::cout << std::setw(24) << t.name << std::setw(10) << t.role << std::setw(26) << t.created_at
              << (t.revoked_at.empty() ? "-" : t.revoked_at) << "\n";
  }
}

}  // namespace

int token_main(int argc, char** argv) {
  CLI::App app{"jointrigd token: manage the access tokens of the HTTP API", "jointrigd token"};
  app.require_subcommand(1);
  app.fallthrough();  // --db, --config and --json may also follow the verb
  DaemonOptions options;
  bool json = false;
  app.add_option("--config", options.config_path, "TOML configuration file");
  app.add_option("--db", options.database_path, "SQLite database file");
  app.add_flag("--json", json, "Print JSON");

  std::string role, name;
  CLI::App* create = app.add_subcommand("create", "Create a token and print its secret once");
  create->add_option("--role", role, "viewer, operator or admin")->required();
  create->add_option("--name", name, "1-64 characters of [A-Za-z0-9_.-] (default: role-xxxxxxxx)");
  CLI::App* list = app.add_subcommand("list", "List tokens (names and roles, never secrets)");
  std::string revoke_name;
  CLI::App* revoke = app.add_subcommand("revoke", "Revoke a token");
  revoke->add_option("name", revoke_name, "The token's name")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return cli::kExitBadInput;
  }

  try {
    const DaemonConfig config = resolve_config(options);
    if (create->parsed()) {  // bad input must not create a database file
      parse_token_role(role);
      if (!name.empty()) validate_token_name(name);
    }
    db::Store store(config.database_path);
    TokenStore tokens(store);
    if (create->parsed()) {
      if (name.empty()) name = role + "-" + to_hex(random_bytes(4));
      const CreatedToken t = tokens.create(name, role);
      if (json) {
        cli::print_json(to_json(t));
      } else {
        std::cout << "name:  " << t.name << "\nrole:  " << web::role_name(t.role)
                  << "\ntoken: " << t.token << "\n";
        std::cerr << "jointrigd token: the token is shown only this once; keep it secret\n";
      }
    } else if (list->parsed()) {
      const auto all = tokens.list();
      if (json) {
        cli::print_json(tokens_json(all));
      } else {
        print_list(all);
      }
    } else if (revoke->parsed()) {
      tokens.revoke(revoke_name);
      if (json) {
        cli::print_json({{"name", revoke_name}, {"revoked", true}});
      } else {
        std::cout << "revoked token " << revoke_name << "\n";
      }
    }
  } catch (const std::invalid_argument& e) {
    return report(json, "bad_input", e.what(), cli::kExitBadInput);
  } catch (const db::Conflict& e) {
    return report(json, "conflict", e.what(), cli::kExitBadInput);
  } catch (const db::NotFound& e) {
    return report(json, "not_found", e.what(), cli::kExitBadInput);
  } catch (const std::exception& e) {
    return report(json, "failed", e.what(), cli::kExitFailed);
  }
  return cli::kExitOk;
}

}  // namespace jointrig
