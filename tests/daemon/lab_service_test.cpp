// The LabService's store-facing paths: samples read a chunk at a time with the run's own
// period, and an e-stop that a failing store cannot delay or undo.

#include "daemon/lab_service.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "daemon/token_store.hpp"
#include "rigs/profile.hpp"

namespace jointrig {
namespace {

struct Fixture {
  db::Store store{":memory:"};
  RigProfile profile = load_profile("default");
  SafetySignals safety;
  DaemonRunner runner{[this] {
                        DaemonRunner::Options o;
                        o.profile = profile;
                        o.loop = LoopConfig{profile.period_s, false, 80, -1, false};
                        o.software_version = "test";
                        return o;
                      }(),
                      safety};
  Scheduler scheduler{store, runner};
  TokenStore auth{store};
  LabService lab{store, scheduler, runner, auth, "test", {}};
};

// An experiment run at `period_s` with channels a (= sample index) and b (= -index), stored as
// chunks 0..3 and 8..11 (frames 4..7 were lost).
std::int64_t stored_run(db::Store& store, double period_s) {
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {"{}", "", "test", 1, period_s});
  std::vector<db::SampleChunk> batch;
  for (const std::int64_t first : {0, 8}) {
    std::vector<double> a, b;
    for (std::int64_t i = first; i < first + 4; ++i) {
      a.push_back(static_cast<double>(i));
      b.push_back(-static_cast<double>(i));
    }
    const std::int64_t k = first / 8;
    batch.push_back({run, "a", k, first, period_s, a});
    batch.push_back({run, "b", k, first, period_s, b});
  }
  store.write_chunks(batch);
  store.transition(e, db::ExperimentStatus::running, db::ExperimentStatus::completed);
  return e;
}

// A run recorded at another period than the daemon's profile now has keeps its own.
TEST(LabService, SamplesOfAStoredRunCarryTheRunsOwnPeriod) {
  Fixture fx;
  const double period_s = 4.0 * fx.profile.period_s;
  const auto e = stored_run(fx.store, period_s);
  EXPECT_EQ(fx.lab.samples(e, {}).period_s, period_s);
  const auto doc = fx.lab.get(e).as_object();
  EXPECT_EQ(doc.at("run").at("period_s").as_double(), period_s);
}

TEST(LabService, SamplesFillGapsWithNanAndHonourWindowAndDecimation) {
  Fixture fx;
  const auto e = stored_run(fx.store, 1e-3);
  web::SampleQuery all;
  const web::SampleSet s = fx.lab.samples(e, all);
  ASSERT_EQ(s.channels, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(s.columns.at(0).size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    if (i >= 4 && i < 8) {
      EXPECT_TRUE(std::isnan(s.columns[0][i])) << i;
    } else {
      EXPECT_EQ(s.columns[0][i], static_cast<double>(i));
      EXPECT_EQ(s.columns[1][i], -static_cast<double>(i));
    }
  }
  web::SampleQuery window;
  window.channels = {"b"};
  window.t0_s = 2e-3;
  window.t1_s = 9e-3;
  window.decimate = 3;
  const web::SampleSet w = fx.lab.samples(e, window);
  EXPECT_EQ(w.first_index, 2u);
  ASSERT_EQ(w.columns.size(), 1u);
  ASSERT_EQ(w.columns[0].size(), 3u);  // samples 2, 5 (lost), 8
  EXPECT_EQ(w.columns[0][0], -2.0);
  EXPECT_TRUE(std::isnan(w.columns[0][1]));
  EXPECT_EQ(w.columns[0][2], -8.0);
}

// A full disk must not turn an e-stop into a 500: the trip and the pause are in memory before
// anything is written.
TEST(LabService, EstopTripsAndPausesWhenTheStoreRefusesWrites) {
  Fixture fx;
  fx.store.set_writer_pragma("query_only", 1);
  EXPECT_NO_THROW(fx.lab.estop("alice"));
  EXPECT_TRUE(fx.runner.tripped());
  EXPECT_TRUE(fx.scheduler.paused());
  EXPECT_TRUE(fx.lab.queue().at("paused").as_bool());
}

}  // namespace
}  // namespace jointrig
