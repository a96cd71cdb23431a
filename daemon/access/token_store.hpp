#pragma once
// Access tokens of the HTTP API over the store. A token is "jtr_" followed by 64 hex digits: 256
// random bits from getrandom(2). The store keeps only its SHA-256 (OpenSSL EVP), so the database
// file never holds a secret; create() returns the secret once. Nothing is cached: every verify()
// and tokens_configured() asks the database, so a token created or revoked by another process
// (`jointrigd token ...` while the daemon runs) counts at once. The auth mode, though, is fixed
// at construction (the daemon's http.auth): in AuthMode::tokens, revoking the last token leaves
// every caller without rights rather than turning authentication off. Never called from the tick.

#include <boost/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "db/store.hpp"
#include "web/auth.hpp"

namespace jointrig {

struct CreatedToken {
  std::string name;
  web::Role role = web::Role::none;
  std::string token;  ///< the secret: shown once, stored nowhere
};

class TokenStore : public web::Authenticator {
 public:
  explicit TokenStore(db::Store& store, web::AuthMode mode = web::AuthMode::tokens)
      : store_(store), mode_(mode) {}

  /// Creates a token. Throws std::invalid_argument naming "name" (1-64 characters of
  /// [A-Za-z0-9_.-]) or "role" (viewer, operator, admin), db::Conflict if an active token has
  /// this name.
  CreatedToken create(const std::string& name, const std::string& role);
  /// Revokes the active token `name`; db::NotFound if there is none.
  void revoke(const std::string& name);
  /// All tokens (active and revoked) by name, without hashes or secrets.
  [[nodiscard]] std::vector<db::TokenRecord> list();

  /// True while at least one active token exists (informational: it does not change the mode).
  [[nodiscard]] bool tokens_configured() const;
  [[nodiscard]] web::AuthMode mode() const override { return mode_; }
  [[nodiscard]] std::optional<Identity> verify(const std::string& token) const override;

 private:
  db::Store& store_;
  web::AuthMode mode_;
};

/// Throws std::invalid_argument naming "name" unless 1-64 characters of [A-Za-z0-9_.-].
void validate_token_name(const std::string& name);
/// viewer, operator or admin; throws std::invalid_argument naming "role" otherwise.
web::Role parse_token_role(const std::string& role);

/// `bytes` random bytes from getrandom(2); throws std::runtime_error if the kernel fails.
std::string random_bytes(std::size_t bytes);
/// Lower-case hex digits of `bytes`, two per byte.
std::string to_hex(const std::string& bytes);
/// The SHA-256 digest (32 bytes) of `data`.
std::string sha256(const std::string& data);

/// {"name", "role", "created_at", "revoked_at" (null while active)}.
boost::json::object to_json(const db::TokenRecord& t);
/// {"name", "role", "token"}.
boost::json::object to_json(const CreatedToken& t);
/// {"tokens": [to_json(t), ...]}: the answer of GET /api/v1/tokens and `token list --json`.
boost::json::object tokens_json(const std::vector<db::TokenRecord>& tokens);
/// {"revoked": name}: the answer of DELETE /api/v1/tokens/{name}.
boost::json::object revoked_json(const std::string& name);

}  // namespace jointrig
