#include "daemon/access/token_store.hpp"

#include <openssl/evp.h>
#include <sys/random.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "rt_core/core/field_error.hpp"

namespace jointrig {

namespace {

constexpr std::string_view kPrefix = "jtr_";
constexpr std::size_t kSecretBytes = 32;  // 256 bits
constexpr std::size_t kTokenChars = kPrefix.size() + 2 * kSecretBytes;

}  // namespace

std::string to_hex(const std::string& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * bytes.size());
  for (const char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    out += kDigits[b >> 4];
    out += kDigits[b & 0x0fu];
  }
  return out;
}

void validate_token_name(const std::string& name) {
  if (name.empty() || name.size() > 64) {
    throw FieldError("name", "name: must be 1 to 64 characters long");
  }
  for (const char c : name) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) throw FieldError("name", "name: only letters, digits, '_', '.' and '-' are allowed");
  }
}

web::Role parse_token_role(const std::string& role) {
  if (auto r = web::parse_role(role)) return *r;
  throw FieldError("role", "role: must be viewer, operator or admin (got '" + role + "')");
}

std::string random_bytes(std::size_t bytes) {
  std::string out(bytes, '\0');
  std::size_t filled = 0;
  while (filled < bytes) {
    const ssize_t n = getrandom(out.data() + filled, bytes - filled, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("getrandom: ") + std::strerror(errno));
    }
    filled += static_cast<std::size_t>(n);
  }
  return out;
}

std::string sha256(const std::string& data) {
  std::string digest(EVP_MAX_MD_SIZE, '\0');
  unsigned int size = 0;
  if (EVP_Digest(data.data(), data.size(), reinterpret_cast<unsigned char*>(digest.data()), &size,
                 EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("sha256: EVP_Digest failed");
  }
  digest.resize(size);
  return digest;
}

CreatedToken TokenStore::create(const std::string& name, const std::string& role) {
  validate_token_name(name);
  const web::Role r = parse_token_role(role);
  CreatedToken created{name, r, std::string(kPrefix) + to_hex(random_bytes(kSecretBytes))};
  store_.add_token(name, web::role_name(r), sha256(created.token));
  return created;
}

void TokenStore::revoke(const std::string& name) {
  store_.revoke_token(name);
}

std::vector<db::TokenRecord> TokenStore::list() {
  return store_.tokens();
}

bool TokenStore::tokens_configured() const {
  return store_.count_active_tokens() > 0;
}

std::optional<web::Authenticator::Identity> TokenStore::verify(const std::string& token) const {
  // Anything not shaped like our tokens cannot match; do not bother the database with it.
  if (token.size() != kTokenChars || token.compare(0, kPrefix.size(), kPrefix) != 0) {
    return std::nullopt;
  }
  const auto record = store_.find_token_by_hash(sha256(token));
  if (!record) return std::nullopt;
  const auto role = web::parse_role(record->role);
  if (!role) return std::nullopt;  // the schema's CHECK makes this unreachable
  return Identity{*role, record->name};
}

boost::json::object to_json(const db::TokenRecord& t) {
  return {{"name", t.name},
          {"role", t.role},
          {"created_at", t.created_at},
          {"revoked_at",
           t.revoked_at.empty() ? boost::json::value(nullptr) : boost::json::value(t.revoked_at)}};
}

boost::json::object to_json(const CreatedToken& t) {
  return {{"name", t.name}, {"role", web::role_name(t.role)}, {"token", t.token}};
}

boost::json::object tokens_json(const std::vector<db::TokenRecord>& tokens) {
  boost::json::array out;
  for (const auto& t : tokens) out.push_back(to_json(t));
  return {{"tokens", std::move(out)}};
}

boost::json::object revoked_json(const std::string& name) {
  return {{"revoked", name}};
}

}  // namespace jointrig
