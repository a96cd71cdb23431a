// The HDF5 export, read by readers that are not ours: h5dump (hdf5-tools) always, h5py when
// python3 has it (skipped with a message otherwise). `jointrig run --hdf5`, the daemon's
// GET .../samples?format=hdf5 and `jointrig fetch --format hdf5` write the same samples.

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;
using test::read_file;
using test::run_command;

fs::path source(const std::string& rel) {
  return test::source_dir() / rel;
}

class Hdf5ExportTest : public test::DaemonTest {
 protected:
  Hdf5ExportTest() : DaemonTest("jointrig-hdf5") {}
  // h5dump's header of a file (datasets, their filters and attributes; no data).
  static std::string header(const fs::path& file) {
    const auto r = run_command("h5dump -H -p " + file.string() + " 2>&1");
    EXPECT_EQ(r.status, 0) << r.out;
    return r.out;
  }
  // One dataset's values as h5dump prints them, every digit of each double.
  std::vector<double> values(const fs::path& file, const std::string& dataset) {
    const fs::path out = dir_ / "values.txt";
    const auto r = run_command("h5dump -m %.17g -y -w 0 -d '/" + dataset + "' -o " + out.string() +
                               " " + file.string() + " > /dev/null 2>&1");
    EXPECT_EQ(r.status, 0) << dataset;
    std::vector<double> v;
    std::istringstream in(read_file(out));
    for (std::string item; std::getline(in, item, ',');) {
      const auto start = item.find_first_not_of(" \n\t");
      if (start == std::string::npos) continue;
      v.push_back(std::strtod(item.c_str() + start, nullptr));
    }
    return v;
  }
  // `jointrig run PLAN --out DIR --hdf5 FILE`; the CSV's columns by name.
  std::map<std::string, std::vector<double>> run_offline(const fs::path& plan,
                                                         const fs::path& hdf5) {
    const fs::path out = dir_ / "offline";
    const auto r = test::run_cli("run " + plan.string() + " --out " + out.string() + " --hdf5 " +
                                 hdf5.string() + " --json");
    EXPECT_EQ(r.status, 0) << r.out;
    std::map<std::string, std::vector<double>> cols;
    std::istringstream in(read_file(out / "samples.csv"));
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    std::stringstream hs(line);
    for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
    while (std::getline(in, line)) {
      std::stringstream ls(line);
      std::size_t i = 0;
      for (std::string v; std::getline(ls, v, ','); ++i) {
        cols[names.at(i)].push_back(std::strtod(v.c_str(), nullptr));
      }
    }
    return cols;
  }
};

TEST_F(Hdf5ExportTest, RunWritesOneCompressedDatasetPerChannelWithTheRunAsAttributes) {
  const fs::path file = dir_ / "step.h5";
  const auto csv = run_offline(source("rigs/plans/step.json"), file);
  ASSERT_TRUE(fs::exists(file));
  const std::string h = header(file);
  for (const char* want :
       {"DATASET \"tau_s_Nm\"", "DATASET \"a_l_rad_s2\"", "DATASET \"t_s\"", "H5T_IEEE_F64LE",
        "CHUNKED ( 8192 )", "SHUFFLE", "COMPRESSION DEFLATE { LEVEL 4 }", "ATTRIBUTE \"units\"",
        "ATTRIBUTE \"plan\"", "ATTRIBUTE \"software_version\"", "ATTRIBUTE \"profile\"",
        "ATTRIBUTE \"profile_snapshot\"", "ATTRIBUTE \"period_s\"", "ATTRIBUTE \"metrics\"",
        "ATTRIBUTE \"controller\"", "GROUP \"gains\"", "DATASET \"K_pt\"", "ATTRIBUTE \"samples\"",
        "H5T_CSET_UTF8"}) {
    EXPECT_NE(h.find(want), std::string::npos) << want << "\n" << h.substr(0, 4000);
  }
  // Every channel of the CSV, every sample, bit for bit.
  ASSERT_FALSE(csv.empty());
  for (const auto& [name, column] : csv) {
    const std::vector<double> got = values(file, name);
    ASSERT_EQ(got.size(), column.size()) << name;
    for (std::size_t i = 0; i < column.size(); ++i) ASSERT_EQ(got[i], column[i]) << name << i;
  }
  // Units and names, as a reader finds them.
  for (const auto& [attribute, value] :
       std::vector<std::pair<std::string, std::string>>{{"/tau_s_Nm/units", "N m"},
                                                        {"/a_l_rad_s2/units", "rad/s^2"},
                                                        {"/t_s/units", "s"},
                                                        {"/gains/K_pt/units", "A/(N m)"},
                                                        {"/controller", "ttc_mnc"},
                                                        {"/type", "step"},
                                                        {"/status", "completed"}}) {
    const auto r = run_command("h5dump -a " + attribute + " " + file.string());
    EXPECT_NE(r.out.find("\"" + value + "\""), std::string::npos) << attribute << "\n" << r.out;
  }
}

// h5py (python3-h5py), the reader most of the field uses; pandas reads through it.
TEST_F(Hdf5ExportTest, H5pyReadsTheChannelsAndTheAttributes) {
  std::string python;
  for (const char* p : {"python3", "/usr/bin/python3"}) {
    if (run_command(std::string(p) + " -c 'import h5py' > /dev/null 2>&1").status == 0) {
      python = p;
      break;
    }
  }
  if (python.empty()) GTEST_SKIP() << "h5py is not installed (apt-get install python3-h5py)";
  const fs::path file = dir_ / "backdrive.h5";
  const auto csv = run_offline(source("rigs/plans/backdrive.json"), file);
  const fs::path script = dir_ / "read.py";
  std::ofstream(script) << R"(import h5py, json, sys
f = h5py.File(sys.argv[1], "r")
assert f.attrs["format"] == "jointrig-samples", f.attrs["format"]
plan = json.loads(f.attrs["plan"])
metrics = json.loads(f.attrs["metrics"])
channels = list(f.attrs["channels"])
n = int(f.attrs["samples"])
assert all(f[c].shape == (n,) for c in channels)
t = f["t_s"][()]
ts = float(f.attrs["period_s"])
assert abs(t[1] - t[0] - ts) < 1e-12
print(json.dumps({"type": plan["type"], "controller": str(f.attrs["controller"]),
                  "n": n, "channels": channels, "units": f["tau_s_Nm"].attrs["units"],
                  "gains": {k: float(f["gains"][k][()]) for k in f["gains"]},
                  "tau_s_sum": float(f["tau_s_Nm"][()].sum()),
                  "gbf_low_db": metrics.get("gbf_low_db"),
                  "version": f.attrs["software_version"]}))
)";
  const auto r = run_command(python + " " + script.string() + " " + file.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const json::object doc = json::parse(r.out).as_object();
  EXPECT_EQ(doc.at("type").as_string(), "backdrive");
  EXPECT_EQ(doc.at("units").as_string(), "N m");
  EXPECT_EQ(static_cast<std::size_t>(doc.at("n").as_int64()), csv.at("tau_s_Nm").size());
  double sum = 0.0;
  for (const double v : csv.at("tau_s_Nm")) sum += v;
  EXPECT_NEAR(doc.at("tau_s_sum").as_double(), sum, 1e-9 * (1.0 + std::abs(sum)));
  EXPECT_FALSE(doc.at("gains").as_object().empty());
  EXPECT_NE(doc.at("version").as_string(), "unknown");
}

// The daemon's export holds the offline run's samples bit for bit, and its own record: the
// experiment id, the timing; fetch --format hdf5 writes that file.
TEST_F(Hdf5ExportTest, TheDaemonsExportEqualsTheOfflineRunAndFetchWritesIt) {
  const fs::path plan = source("rigs/plans/contact.json");
  const fs::path offline = dir_ / "offline.h5";
  (void)run_offline(plan, offline);
  daemon_ = std::make_unique<test::DaemonProcess>(JOINTRIGD_PATH, dir_ / "lab.db",
                                                  std::vector<std::string>{"--pace", "fast"});
  const auto posted = test::http_request(daemon_->port(), "POST", "/api/v1/experiments",
                                         read_file(plan), {{"Content-Type", "application/json"}});
  ASSERT_EQ(posted.status, 201u) << posted.body;
  const std::string id = std::to_string(json::parse(posted.body).at("id").as_int64());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::string status;
  while (std::chrono::steady_clock::now() < deadline) {
    status =
        json::parse(test::http_request(daemon_->port(), "GET", "/api/v1/experiments/" + id).body)
            .at("status")
            .as_string();
    if (status != "queued" && status != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(status, "completed");

  const auto got = test::http_request(daemon_->port(), "GET",
                                      "/api/v1/experiments/" + id + "/samples?format=hdf5");
  ASSERT_EQ(got.status, 200u) << got.body;
  EXPECT_EQ(got.headers.at("Content-Type"), "application/x-hdf5");
  // Streamed from the written file, a slice at a time, not one answer built in memory.
  EXPECT_EQ(got.headers.count("Transfer-Encoding") ? got.headers.at("Transfer-Encoding") : "",
            "chunked");
  EXPECT_EQ(got.headers.count("Content-Length"), 0u);
  const fs::path online = dir_ / "online.h5";
  std::ofstream(online, std::ios::binary) << got.body;
  const std::string h = header(online);
  for (const char* want : {"ATTRIBUTE \"experiment_id\"", "GROUP \"timing\"",
                           "ATTRIBUTE \"overruns\"", "ATTRIBUTE \"wakeup_latency_p99_us\"",
                           "ATTRIBUTE \"started_at\"", "ATTRIBUTE \"exported_by\""}) {
    EXPECT_NE(h.find(want), std::string::npos) << want;
  }
  // The simulated rig has no bus: no rig_health group (the CAN rig's: can_rig_daemon_test).
  EXPECT_EQ(h.find("GROUP \"rig_health\""), std::string::npos);
  for (const char* channel : {"tau_s_Nm", "a_l_rad_s2", "iq_ref_A", "sim.in_contact", "t_s"}) {
    const auto a = values(online, channel);
    ASSERT_FALSE(a.empty()) << channel;
    EXPECT_EQ(a, values(offline, channel)) << channel;
  }

  // fetch --format hdf5: the same bytes as the route's.
  const fs::path out = dir_ / "fetched";
  const auto fetched =
      run_command(std::string(JOINTRIG_CLI_PATH) + " fetch " + id + " --format hdf5 --out " +
                  out.string() + " --url http://127.0.0.1:" + std::to_string(daemon_->port()));
  ASSERT_EQ(fetched.status, 0) << fetched.out;
  EXPECT_EQ(values(out / "samples.h5", "tau_s_Nm"), values(online, "tau_s_Nm"));

  // A window and a channel list apply as to CSV; a bad format names the parameter.
  const auto part = test::http_request(
      daemon_->port(), "GET",
      "/api/v1/experiments/" + id + "/samples?format=hdf5&channels=tau_s_Nm&t0_s=0.1&decimate=4");
  ASSERT_EQ(part.status, 200u);
  const fs::path window = dir_ / "window.h5";
  std::ofstream(window, std::ios::binary) << part.body;
  const auto full = values(online, "tau_s_Nm");
  const auto cut = values(window, "tau_s_Nm");
  ASSERT_FALSE(cut.empty());
  EXPECT_EQ(cut.front(), full.at(800));  // t0_s = 0.1 s = 800 Ts
  EXPECT_EQ(cut.at(1), full.at(804));
  EXPECT_EQ(header(window).find("DATASET \"a_l_rad_s2\""), std::string::npos);
  const auto bad = test::http_request(daemon_->port(), "GET",
                                      "/api/v1/experiments/" + id + "/samples?format=xlsx");
  EXPECT_EQ(bad.status, 400u);
  EXPECT_EQ(json::parse(bad.body).at("error").at("field").as_string(), "format");
}

}  // namespace
}  // namespace jointrig
