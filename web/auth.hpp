#pragma once
// Who a caller of the HTTP API is: the roles, the daemon's authentication mode, and the interface
// that identifies a bearer token. Plain types, no Beast: the token store (daemon/access) and the
// configuration implement and read them without linking the server.

#include <optional>
#include <string>

namespace jointrig::web {

/// Access roles, ordered: each includes the rights of the ones before it.
enum class Role { none, viewer, operator_, admin };
const char* role_name(Role r);
std::optional<Role> parse_role(const std::string& s);

/// How callers are identified; fixed at start.
enum class AuthMode {
  tokens,  ///< bearer tokens; without one a caller has Role::none (even with zero tokens)
  none,    ///< every caller is an admin; loopback addresses only
};
const char* auth_mode_name(AuthMode mode);

/// Who the caller is.
class Authenticator {
 public:
  virtual ~Authenticator() = default;
  struct Identity {
    Role role;
    std::string name;
  };
  /// The mode chosen at start; it does not change while the server runs.
  [[nodiscard]] virtual AuthMode mode() const = 0;
  /// The identity of a bearer token, or nullopt if unknown.
  [[nodiscard]] virtual std::optional<Identity> verify(const std::string& token) const = 0;
};

}  // namespace jointrig::web
