// `jointrigd token ...` run as a process against a database file.

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/access/token_store.hpp"
#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

using Result = test::CliResult;

// Runs `jointrigd token <args>`; stdout captured, and stderr too when `with_stderr`.
Result run_token(const std::string& args, bool with_stderr = false) {
  return test::run_command(std::string(JOINTRIGD_PATH) + " token " + args +
                           (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

bool accepted(const std::string& db_path, const std::string& token, web::Role role,
              const std::string& name) {
  db::Store store(db_path);
  const auto id = TokenStore(store).verify(token);
  return id && id->role == role && id->name == name;
}

class CliToken : public ::testing::Test {
 protected:
  test::TempDir dir_;
  std::string db_ = dir_.file("jointrig.db");
  std::string opt_ = " --db " + db_;
};

TEST_F(CliToken, CreateJsonPrintsTheSecretThatTheDatabaseAccepts) {
  const Result r = run_token("create --role operator --name ci --json" + opt_);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  EXPECT_EQ(v.at("name").as_string(), "ci");
  EXPECT_EQ(v.at("role").as_string(), "operator");
  const std::string token(v.at("token").as_string());
  EXPECT_TRUE(accepted(db_, token, web::Role::operator_, "ci"));

  const Result list = run_token("list --json" + opt_);
  ASSERT_EQ(list.status, 0) << list.out;
  EXPECT_EQ(list.out.find(token), std::string::npos);  // never the secret again
  const auto tokens = boost::json::parse(list.out).at("tokens").as_array();
  ASSERT_EQ(tokens.size(), 1u);
  EXPECT_EQ(tokens[0].at("name").as_string(), "ci");
  EXPECT_EQ(tokens[0].at("role").as_string(), "operator");
  EXPECT_TRUE(tokens[0].at("revoked_at").is_null());
}

TEST_F(CliToken, CreateTextPrintsNameRoleAndToken) {
  const Result r = run_token("create --role admin --name alice" + opt_);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("name:  alice\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("role:  admin\n"), std::string::npos) << r.out;
  const auto at = r.out.find("token: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::string token = r.out.substr(at + 7, 4 + 64);
  EXPECT_TRUE(accepted(db_, token, web::Role::admin, "alice"));
}

TEST_F(CliToken, WithoutANameTheRoleNamesTheToken) {
  const Result r = run_token("--db " + db_ + " create --role viewer --json");  // --db first
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  const std::string name(v.at("name").as_string());
  EXPECT_EQ(name.rfind("viewer-", 0), 0u) << name;
  EXPECT_EQ(name.size(), 7u + 8u) << name;
  EXPECT_TRUE(accepted(db_, std::string(v.at("token").as_string()), web::Role::viewer, name));
}

TEST_F(CliToken, RevokeStopsTheTokenAndASecondRevokeIsBadInput) {
  const Result c = run_token("create --role operator --name ci --json" + opt_);
  ASSERT_EQ(c.status, 0) << c.out;
  const std::string token(boost::json::parse(c.out).at("token").as_string());
  const Result r = run_token("revoke ci" + opt_);
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(accepted(db_, token, web::Role::operator_, "ci"));
  const Result again = run_token("revoke ci --json" + opt_);
  EXPECT_EQ(again.status, 2);
  EXPECT_EQ(boost::json::parse(again.out).at("error").at("code").as_string(), "not_found");
  EXPECT_NE(again.out.find("name"), std::string::npos) << again.out;
}

TEST_F(CliToken, BadInputExitsTwoNamingTheField) {
  Result r = run_token("create --role root --json" + opt_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(boost::json::parse(r.out).at("error").at("message").as_string().find("role"),
            std::string::npos)
      << r.out;
  r = run_token("create --role viewer --name 'a b'" + opt_, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("name:"), std::string::npos) << r.out;
  r = run_token("create --name x" + opt_, true);  // --role is required
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--role"), std::string::npos) << r.out;
  r = run_token("create --role viewer --db ''", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--db"), std::string::npos) << r.out;
  r = run_token("bogus" + opt_, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(std::filesystem::exists(db_));  // bad input creates no database

  ASSERT_EQ(run_token("create --role viewer --name dup" + opt_).status, 0);
  r = run_token("create --role admin --name dup --json" + opt_);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(boost::json::parse(r.out).at("error").at("code").as_string(), "conflict");
  // Nothing of the failed attempts was stored.
  const auto tokens = boost::json::parse(run_token("list --json" + opt_).out).at("tokens");
  ASSERT_EQ(tokens.as_array().size(), 1u);
  EXPECT_EQ(tokens.at(0).at("role").as_string(), "viewer");
}

// Without --db the database is the config file's, as for the daemon.
TEST_F(CliToken, TheConfigFileNamesTheDatabase) {
  const std::string config = dir_.file("jointrigd.toml");
  const std::string from_config = dir_.file("from_config.db");
  std::ofstream(config) << "[database]\npath = \"" << from_config << "\"\n";
  const Result r = run_token("create --role admin --name ops --json --config " + config);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(accepted(from_config, std::string(boost::json::parse(r.out).at("token").as_string()),
                       web::Role::admin, "ops"));
}

}  // namespace
}  // namespace jointrig
