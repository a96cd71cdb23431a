// TokenStore: secrets out once, hashes in the database, verify() against the database.

#include "daemon/access/token_store.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "db/errors.hpp"
#include "rt_core/core/field_error.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

using web::Role;

std::string expect_invalid(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument";
  return {};
}

using test::read_file;

// FIPS 180-2, appendix B.1 and B.2 ("abc" and the 448-bit message), and the empty string.
TEST(TokenStore, Sha256MatchesTheStandardsTestVectors) {
  EXPECT_EQ(to_hex(sha256("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(to_hex(sha256("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(to_hex(sha256("")), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(TokenStore, CreateVerifyRevoke) {
  db::Store store(":memory:");
  TokenStore tokens(store);
  EXPECT_FALSE(tokens.tokens_configured());

  const CreatedToken ci = tokens.create("ci-runner", "operator");
  EXPECT_EQ(ci.name, "ci-runner");
  EXPECT_EQ(ci.role, Role::operator_);
  ASSERT_EQ(ci.token.size(), 4u + 64u);
  EXPECT_EQ(ci.token.substr(0, 4), "jtr_");
  EXPECT_EQ(ci.token.find_first_not_of("0123456789abcdef", 4), std::string::npos);
  EXPECT_TRUE(tokens.tokens_configured());

  const CreatedToken admin = tokens.create("alice", "admin");
  EXPECT_NE(admin.token, ci.token);

  auto id = tokens.verify(ci.token);
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(id->role, Role::operator_);
  EXPECT_EQ(id->name, "ci-runner");
  id = tokens.verify(admin.token);
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(id->role, Role::admin);
  EXPECT_EQ(id->name, "alice");

  tokens.revoke("ci-runner");
  EXPECT_FALSE(tokens.verify(ci.token).has_value());
  EXPECT_TRUE(tokens.verify(admin.token).has_value());
  EXPECT_TRUE(tokens.tokens_configured());
  tokens.revoke("alice");
  EXPECT_FALSE(tokens.tokens_configured());
  EXPECT_THROW(tokens.revoke("alice"), db::NotFound);
  EXPECT_THROW(tokens.revoke("nobody"), db::NotFound);
}

TEST(TokenStore, WrongTokensAreRejected) {
  db::Store store(":memory:");
  TokenStore tokens(store);
  const std::string good = tokens.create("viewer1", "viewer").token;
  std::string flipped = good;
  flipped.back() = flipped.back() == '0' ? '1' : '0';
  for (const std::string& bad :
       {std::string(), std::string("jtr_"), flipped, good.substr(0, good.size() - 1), good + "0",
        "xyz_" + good.substr(4), std::string(good.size(), 'a')}) {
    EXPECT_FALSE(tokens.verify(bad).has_value()) << bad;
  }
  EXPECT_TRUE(tokens.verify(good).has_value());
}

TEST(TokenStore, ListShowsNamesAndRolesOnly) {
  db::Store store(":memory:");
  TokenStore tokens(store);
  const std::string secret = tokens.create("b", "viewer").token;
  tokens.create("a", "admin");
  tokens.revoke("b");
  const auto all = tokens.list();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "a");
  EXPECT_EQ(all[0].role, "admin");
  EXPECT_EQ(all[1].role, "viewer");
  EXPECT_FALSE(all[1].revoked_at.empty());

  const std::string json = boost::json::serialize(tokens_json(all));
  EXPECT_EQ(json.find(secret), std::string::npos);
  const auto v = boost::json::parse(json).as_object().at("tokens").as_array();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_TRUE(v[0].at("revoked_at").is_null());
  EXPECT_TRUE(v[1].at("revoked_at").is_string());
  EXPECT_EQ(v[0].as_object().size(), 4u);  // name, role, created_at, revoked_at: no hash
}

// The database file holds the SHA-256 of the secret, and neither the secret nor its random part.
TEST(TokenStore, TheDatabaseHoldsTheHashNotTheSecret) {
  test::TempDir dir;
  const std::string path = dir.file("jointrig.db");
  std::string secret;
  {
    db::Store store(path);
    secret = TokenStore(store).create("ops", "admin").token;
  }
  std::string bytes = read_file(path);
  bytes += read_file(path + "-wal");  // nothing may hide in the write-ahead log either
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes.find(secret), std::string::npos);
  EXPECT_EQ(bytes.find(secret.substr(4)), std::string::npos);
  EXPECT_NE(bytes.find(sha256(secret)), std::string::npos);
  EXPECT_NE(bytes.find("ops"), std::string::npos);  // the file was readable and is the right one
}

TEST(TokenStore, NamesAreValidated) {
  db::Store store(":memory:");
  TokenStore tokens(store);
  for (const std::string& bad :
       {std::string(), std::string(65, 'a'), std::string("has space"), std::string("a/b"),
        std::string("semi;colon"), std::string("ünï")}) {
    const std::string msg = expect_invalid([&] { tokens.create(bad, "viewer"); });
    EXPECT_EQ(msg.rfind("name:", 0), 0u) << bad << ": " << msg;
  }
  for (const std::string& good : {std::string("a"), std::string(64, 'z'), std::string("A.b_c-9")}) {
    EXPECT_NO_THROW(tokens.create(good, "viewer")) << good;
  }
  EXPECT_EQ(store.count_active_tokens(), 3);
  EXPECT_THROW(tokens.create("a", "admin"), db::Conflict);
}

// The errors name their field in field(), which the API's error body carries.
TEST(TokenStore, ValidationErrorsCarryTheirField) {
  const auto field_of = [](const auto& f) {
    try {
      f();
    } catch (const FieldError& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  EXPECT_EQ(field_of([] { validate_token_name("has space"); }), "name");
  EXPECT_EQ(field_of([] { validate_token_name(""); }), "name");
  EXPECT_EQ(field_of([] { (void)parse_token_role("root"); }), "role");
}

// One JSON form per answer: GET /tokens and `token list --json` (tokens_json), POST /tokens
// (to_json of the created token), DELETE /tokens/{name} (revoked_json).
TEST(TokenStore, CreatedAndRevokedTokensHaveOneJsonForm) {
  db::Store store(":memory:");
  TokenStore tokens(store);
  const CreatedToken t = tokens.create("ci", "operator");
  const boost::json::object created = to_json(t);
  EXPECT_EQ(created,
            (boost::json::object{{"name", "ci"}, {"role", "operator"}, {"token", t.token}}));
  EXPECT_EQ(revoked_json("ci"), (boost::json::object{{"revoked", "ci"}}));
  const boost::json::object list = tokens_json(tokens.list());
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list.at("tokens").as_array().at(0), boost::json::value(to_json(tokens.list().at(0))));
}

TEST(TokenStore, RolesAreValidated) {
  db::Store store(":memory:");
  TokenStore tokens(store);
  for (const char* bad : {"", "none", "root", "Admin", "operator_"}) {
    const std::string msg = expect_invalid([&] { tokens.create("x", bad); });
    EXPECT_EQ(msg.rfind("role:", 0), 0u) << bad << ": " << msg;
  }
  EXPECT_FALSE(tokens.tokens_configured());  // nothing was half-created
  EXPECT_EQ(tokens.create("v", "viewer").role, Role::viewer);
  EXPECT_EQ(tokens.create("o", "operator").role, Role::operator_);
  EXPECT_EQ(tokens.create("a", "admin").role, Role::admin);
}

// A token created through another connection (`jointrigd token create` while the daemon runs)
// is accepted by the daemon's TokenStore at once, and a revocation there takes effect at once.
TEST(TokenStore, SeesTokensOfOtherProcessesAtOnce) {
  test::TempDir dir;
  const std::string path = dir.file("jointrig.db");
  db::Store daemon_db(path);
  const TokenStore daemon(daemon_db);
  EXPECT_FALSE(daemon.tokens_configured());
  std::string secret;
  {
    db::Store cli_db(path);
    secret = TokenStore(cli_db).create("late", "operator").token;
  }
  EXPECT_TRUE(daemon.tokens_configured());
  ASSERT_TRUE(daemon.verify(secret).has_value());
  {
    db::Store cli_db(path);
    TokenStore(cli_db).revoke("late");
  }
  EXPECT_FALSE(daemon.verify(secret).has_value());
  EXPECT_FALSE(daemon.tokens_configured());
}

TEST(TokenStore, RandomBytesAreDistinct) {
  std::set<std::string> seen;
  for (int i = 0; i < 64; ++i) {
    const std::string b = random_bytes(32);
    ASSERT_EQ(b.size(), 32u);
    seen.insert(b);
  }
  EXPECT_EQ(seen.size(), 64u);  // a repeat of 256 random bits would mean a broken source
}

}  // namespace
}  // namespace jointrig
