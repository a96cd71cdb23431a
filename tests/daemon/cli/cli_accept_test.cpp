// `jointrig accept` through the binary: its bad-input paths (exit 2, the field named). The
// battery's verdicts are tested with fake tests (tests/daemon/acceptance/); here the registry is
// the real one.
#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "tests/daemon/cli/run_cli.hpp"

namespace {

namespace fs = std::filesystem;
using jointrig::test::run_cli;

fs::path write_recipe(const std::string& name, const std::string& text) {
  fs::path p = fs::path(testing::TempDir()) / ("jointrig_recipe_" + name + ".toml");
  std::ofstream(p) << text;
  return p;
}

// The "field" of `jointrig accept ARGS --json`, which must exit 2.
std::string bad_field(const std::string& args) {
  const auto r = run_cli("accept " + args + " --json");
  EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
  try {
    const auto doc = boost::json::parse(r.out).as_object();
    const auto& e = doc.at("error").as_object();
    EXPECT_EQ(e.at("code").as_string(), "bad_input");
    return e.contains("field") ? std::string(e.at("field").as_string()) : "";
  } catch (const std::exception& e) {
    ADD_FAILURE() << args << ": " << e.what() << "\n" << r.out;
    return "";
  }
}

constexpr const char* kHead = "version = 1\nvariant = \"default\"\ncontroller = \"ttc_mnc\"\n";

TEST(CliAccept, BadInputExitsTwoNamingTheField) {
  const fs::path unknown = write_recipe("unknown", std::string(kHead) +
                                                       "[tests.no_such_test.x_Nm]\nunit = \"N m\"\n"
                                                       "low = 0\n");
  const fs::path no_version = write_recipe("noversion", "variant = \"v\"\ncontroller = \"none\"\n");
  const fs::path bad_controller =
      write_recipe("badctl", "version = 1\nvariant = \"v\"\ncontroller = \"nope\"\n[tests.x.y]\n");
  const fs::path garbled = write_recipe("garbled", "version = [\n");
  EXPECT_EQ(bad_field("--recipe " + unknown.string()), "--serial");
  EXPECT_EQ(bad_field("--serial 'J 1' --recipe " + unknown.string()), "--serial");
  EXPECT_EQ(bad_field("--serial J-1"), "--recipe");
  EXPECT_EQ(bad_field("--serial J-1 --recipe /nonexistent/r.toml"), "--recipe");
  EXPECT_EQ(bad_field("--serial J-1 --recipe " + garbled.string()), "--recipe");
  EXPECT_EQ(bad_field("--serial J-1 --recipe " + unknown.string()), "tests.no_such_test");
  EXPECT_EQ(bad_field("--serial J-1 --recipe " + no_version.string()), "version");
  EXPECT_EQ(bad_field("--serial J-1 --recipe " + bad_controller.string()), "controller");
  EXPECT_EQ(bad_field("--serial J-1 --recipe " + unknown.string() + " --profile nonesuch"),
            "--profile");
  EXPECT_EQ(bad_field("limits --recipe " + unknown.string() + " --from-golden a"), "--from-golden");
  EXPECT_EQ(bad_field("limits --from-golden a b"), "--recipe");
}

TEST(CliAccept, BadInputWritesNothing) {
  const fs::path out = fs::path(testing::TempDir()) / "jointrig_accept_nothing";
  fs::remove_all(out);
  const fs::path unknown = write_recipe("unknown2", std::string(kHead) + "[tests.no_such_test]\n");
  const auto r =
      run_cli("accept --serial J-1 --recipe " + unknown.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

namespace {

TEST(CliAccept, RendersTheCertificateOfAStoredReport) {
  const std::string fixture = std::string(JOINTRIG_SOURCE_DIR_PATH) +
                              "/tests/daemon/acceptance/fixtures/sample_report.ndjson";
  const fs::path out = fs::path(testing::TempDir()) / "jointrig_fixture_certificate.html";
  fs::remove(out);
  const auto r = run_cli("accept certificate " + fixture + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream in(out);
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* id :
       {"plot-torque_twist", "plot-friction_map", "plot-frf", "plot-step", "plot-contact"}) {
    EXPECT_NE(html.find(id), std::string::npos) << id;
  }
  const fs::path garbled = write_recipe("not_a_report", "{\"record\":\"measurement\"}\n");
  EXPECT_EQ(bad_field("certificate " + garbled.string()), "report");
}

}  // namespace
