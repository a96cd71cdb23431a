#include "web/auth.hpp"

namespace jointrig::web {

const char* role_name(Role r) {
  switch (r) {
    case Role::none:
      return "none";
    case Role::viewer:
      return "viewer";
    case Role::operator_:
      return "operator";
    case Role::admin:
      return "admin";
  }
  return "none";
}

std::optional<Role> parse_role(const std::string& s) {
  if (s == "viewer") return Role::viewer;
  if (s == "operator") return Role::operator_;
  if (s == "admin") return Role::admin;
  return std::nullopt;
}

const char* auth_mode_name(AuthMode mode) {
  return mode == AuthMode::tokens ? "tokens" : "none";
}

}  // namespace jointrig::web
