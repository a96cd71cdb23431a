// The dashboard's files (issue 11): jointrigd checks its web folder at start and refuses, naming
// the missing file, rather than serve a blank page and a dead E-STOP; an installed jointrigd finds
// the folder next to itself (<exe>/../share/jointrig/web); --web-dir still wins.

#include "web/web_assets.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_process.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

namespace fs = std::filesystem;

const fs::path kSourceWeb = fs::path(JOINTRIG_SOURCE_DIR_PATH) / "web";

bool listed(const std::string& rel) {
  const auto& a = web::web_assets();
  return std::find(a.begin(), a.end(), rel) != a.end();
}

// A web folder with the source tree's static/ and stand-ins for the vendored uPlot.
fs::path make_web_dir(const fs::path& root) {
  fs::path web = root / "web";
  fs::create_directories(web);
  fs::copy(kSourceWeb / "static", web / "static", fs::copy_options::recursive);
  fs::create_directories(web / "node_modules" / "uplot" / "dist");
  std::ofstream(web / "node_modules" / "uplot" / "dist" / "uPlot.esm.js") << "export default 1;";
  std::ofstream(web / "node_modules" / "uplot" / "dist" / "uPlot.min.css") << ".u{}";
  return web;
}

test::CliResult start_daemon(const test::TempDir& dir, const fs::path& web) {
  // A daemon that did start runs until killed: `timeout` ends it (status 137).
  return test::run_command("timeout -s KILL 20 " + std::string(JOINTRIGD_PATH) + " --db " +
                           dir.file("lab.db") + " --http 127.0.0.1:0 --auth none --web-dir " +
                           web.string() + " 2>&1 < /dev/null");
}

TEST(WebAssets, TheListHasEveryStaticFileAndTheVendoredLibraries) {
  for (const auto& e : fs::recursive_directory_iterator(kSourceWeb / "static")) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), kSourceWeb).generic_string();
    EXPECT_TRUE(listed(rel)) << rel;
  }
  EXPECT_TRUE(listed("static/index.html"));
  EXPECT_TRUE(listed("static/js/app.js"));
  EXPECT_TRUE(listed("static/js/pages/rig.js"));
  EXPECT_TRUE(listed("node_modules/uplot/dist/uPlot.esm.js"));   // js/plots.js imports it
  EXPECT_TRUE(listed("node_modules/uplot/dist/uPlot.min.css"));  // index.html links it
}

TEST(WebAssets, TheWebDirIsTheOptionThenNextToTheExecutableThenTheBuildTree) {
  test::TempDir dir;
  const fs::path prefix = dir.file("prefix");
  const fs::path exe = prefix / "bin" / "jointrigd";
  const fs::path build = dir.file("build-web");
  EXPECT_EQ(web::resolve_web_dir(std::nullopt, exe, build), build);  // nothing installed
  fs::create_directories(prefix / "share" / "jointrig" / "web" / "static");
  EXPECT_EQ(web::resolve_web_dir(std::nullopt, exe, build), prefix / "share" / "jointrig" / "web");
  EXPECT_EQ(web::resolve_web_dir(fs::path("/given"), exe, build), fs::path("/given"));
  EXPECT_EQ(web::resolve_web_dir(std::nullopt, fs::path(), build), build);
}

TEST(WebAssets, AMissingModuleIsRefusedAtStartByName) {
  test::TempDir dir;
  const fs::path web = make_web_dir(dir.file("x"));
  ASSERT_EQ(web::missing_web_asset(web), std::nullopt);
  fs::remove(web / "static" / "js" / "progress.js");
  EXPECT_EQ(web::missing_web_asset(web), "static/js/progress.js");
  const auto r = start_daemon(dir, web);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("lacks static/js/progress.js"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find((web / "static" / "js" / "progress.js").string()), std::string::npos)
      << r.out;
}

TEST(WebAssets, AWebFolderWithoutNodeModulesIsRefusedAtStartByName) {
  test::TempDir dir;
  const fs::path web = make_web_dir(dir.file("x"));
  fs::remove_all(web / "node_modules");
  const auto r = start_daemon(dir, web);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("lacks node_modules/uplot/dist/uPlot.esm.js"), std::string::npos) << r.out;
  fs::remove_all(web);
  const auto none = start_daemon(dir, web);  // no folder at all
  EXPECT_EQ(none.status, 2) << none.out;
  EXPECT_NE(none.out.find("lacks static/"), std::string::npos) << none.out;
}

TEST(WebAssets, ACompleteWebFolderIsServed) {
  test::TempDir dir;
  const fs::path web = make_web_dir(dir.file("x"));
  test::DaemonProcess d(JOINTRIGD_PATH, dir.file("lab.db"), {"--web-dir", web.string()});
  EXPECT_NE(d.log().find("dashboard from " + web.string()), std::string::npos) << d.log();
  const auto index = test::http_request(d.port(), "GET", "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_NE(index.body.find("/js/app.js"), std::string::npos);
  const auto vendor = test::http_request(d.port(), "GET", "/vendor/uplot/uPlot.esm.js");
  EXPECT_EQ(vendor.status, 200u);
  EXPECT_EQ(vendor.body, "export default 1;");
  EXPECT_EQ(d.stop(), 0);
}

TEST(WebAssets, NoDashboardServesTheApiOnly) {
  test::TempDir dir;
  test::DaemonProcess d(JOINTRIGD_PATH, dir.file("lab.db"), {"--no-dashboard"});
  EXPECT_NE(d.log().find("no dashboard (--no-dashboard)"), std::string::npos) << d.log();
  EXPECT_EQ(test::http_request(d.port(), "GET", "/").status, 404u);
  EXPECT_EQ(test::http_request(d.port(), "GET", "/api/v1/health").status, 200u);
  EXPECT_EQ(d.stop(), 0);
}

}  // namespace
}  // namespace jointrig
