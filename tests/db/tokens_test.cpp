// The store's access tokens: hashes in, records (never hashes) out.

#include <SQLiteCpp/Database.h>
#include <gtest/gtest.h>

#include <string>

#include "db/store.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig::db {
namespace {

// A distinct 32-byte "hash" per seed character.
std::string hash_of(char c) {
  return std::string(32, c);
}

TEST(StoreTokens, AddListFindRevoke) {
  Store store(":memory:");
  EXPECT_EQ(store.count_active_tokens(), 0);
  EXPECT_TRUE(store.tokens().empty());
  store.add_token("bob", "viewer", hash_of('b'));
  store.add_token("alice", "admin", hash_of('a'));
  EXPECT_EQ(store.count_active_tokens(), 2);

  const auto all = store.tokens();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "alice");  // by name
  EXPECT_EQ(all[0].role, "admin");
  EXPECT_EQ(all[1].name, "bob");
  EXPECT_EQ(all[1].role, "viewer");
  EXPECT_FALSE(all[0].created_at.empty());
  EXPECT_TRUE(all[0].revoked_at.empty());

  const auto found = store.find_token_by_hash(hash_of('a'));
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->name, "alice");
  EXPECT_EQ(found->role, "admin");
  EXPECT_FALSE(store.find_token_by_hash(hash_of('c')).has_value());

  store.revoke_token("alice");
  EXPECT_FALSE(store.find_token_by_hash(hash_of('a')).has_value());
  EXPECT_EQ(store.count_active_tokens(), 1);
  const auto after = store.tokens();
  ASSERT_EQ(after.size(), 2u);  // revoked tokens stay listed, marked
  EXPECT_FALSE(after[0].revoked_at.empty());
  EXPECT_TRUE(after[1].revoked_at.empty());
}

TEST(StoreTokens, AnActiveNameConflictsARevokedOneIsReplaced) {
  Store store(":memory:");
  store.add_token("ci", "operator", hash_of('1'));
  EXPECT_THROW(store.add_token("ci", "admin", hash_of('2')), Conflict);
  // The failed add changed nothing.
  EXPECT_EQ(store.find_token_by_hash(hash_of('1'))->role, "operator");
  EXPECT_FALSE(store.find_token_by_hash(hash_of('2')).has_value());

  store.revoke_token("ci");
  store.add_token("ci", "admin", hash_of('2'));
  EXPECT_FALSE(store.find_token_by_hash(hash_of('1')).has_value());  // the old secret stays dead
  const auto now = store.find_token_by_hash(hash_of('2'));
  ASSERT_TRUE(now.has_value());
  EXPECT_EQ(now->role, "admin");
  EXPECT_TRUE(now->revoked_at.empty());
  EXPECT_EQ(store.tokens().size(), 1u);
}

TEST(StoreTokens, RevokingAnUnknownOrRevokedNameIsNotFound) {
  Store store(":memory:");
  EXPECT_THROW(store.revoke_token("nobody"), NotFound);
  store.add_token("x", "viewer", hash_of('x'));
  store.revoke_token("x");
  EXPECT_THROW(store.revoke_token("x"), NotFound);
}

TEST(StoreTokens, RejectsBadRolesAndHashes) {
  Store store(":memory:");
  EXPECT_THROW(store.add_token("a", "root", hash_of('a')), SQLite::Exception);  // CHECK
  EXPECT_THROW(store.add_token("a", "admin", std::string(31, 'a')), std::invalid_argument);
  EXPECT_THROW(store.add_token("a", "admin", std::string(33, 'a')), std::invalid_argument);
  EXPECT_EQ(store.count_active_tokens(), 0);
}

TEST(StoreTokens, CreationAndRevocationAreLogged) {
  Store store(":memory:");
  store.add_token("ci", "operator", hash_of('c'));
  store.revoke_token("ci");
  const auto events = store.events();
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0].kind, "token");
  EXPECT_EQ(events[0].message, "revoked token ci");
  EXPECT_EQ(events[1].message, "created token ci (operator)");
}

// A token added through one connection is found through another that was already open (the
// daemon's store while `jointrigd token create` runs).
TEST(StoreTokens, VisibleAcrossConnections) {
  test::TempDir dir;
  const std::string path = dir.file("jointrig.db");
  Store daemon(path);
  EXPECT_EQ(daemon.count_active_tokens(), 0);
  {
    Store cli(path);
    cli.add_token("late", "viewer", hash_of('l'));
  }
  EXPECT_EQ(daemon.count_active_tokens(), 1);
  EXPECT_EQ(daemon.find_token_by_hash(hash_of('l'))->name, "late");
}

}  // namespace
}  // namespace jointrig::db
