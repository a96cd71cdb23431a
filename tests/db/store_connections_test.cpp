// The store's connection model and its failure behaviour: reads on read-only connections beside
// the writer, sample windows, one-transaction run ends, errors that name the database, a
// corrupt file refused at open, and the lock that keeps a second daemon off a database.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <thread>

#include "db/database_lock.hpp"
#include "db/store.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig::db {
namespace {

using S = ExperimentStatus;

std::vector<double> ramp(std::int64_t from, std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = static_cast<double>(from + static_cast<std::int64_t>(i));
  return v;
}

// Two channels, chunks of 4 samples at 0..3, 4..7 and (after a gap) 12..15; b = -a.
std::int64_t run_with_chunks(Store& store) {
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  std::vector<SampleChunk> batch;
  const std::int64_t starts[] = {0, 4, 12};
  for (std::int64_t k = 0; k < 3; ++k) {
    auto a = ramp(starts[k], 4);
    auto b = a;
    for (auto& x : b) x = -x;
    batch.push_back({run, "a", k, starts[k], 1e-3, a});
    batch.push_back({run, "b", k, starts[k], 1e-3, b});
  }
  store.write_chunks(batch);
  return run;
}

TEST(StoreConnections, VisitSamplesHandsOutAlignedWindowsInTimeOrder) {
  for (const bool file : {false, true}) {
    test::TempDir dir;
    Store store(file ? dir.file("lab.db") : ":memory:");
    const auto run = run_with_chunks(store);
    std::vector<std::int64_t> firsts;
    std::vector<double> a, b;
    store.visit_samples(run, {"b", "a"}, [&](const SampleWindow& w) {
      firsts.push_back(w.first_sample);
      EXPECT_EQ(w.count, 4u);
      EXPECT_EQ(w.period_s, 1e-3);
      b.insert(b.end(), w.columns[0].begin(), w.columns[0].end());
      a.insert(a.end(), w.columns[1].begin(), w.columns[1].end());
      return true;
    });
    EXPECT_EQ(firsts, (std::vector<std::int64_t>{0, 4, 12}));
    ASSERT_EQ(a.size(), 12u);
    EXPECT_EQ(a[8], 12.0);
    EXPECT_EQ(b[8], -12.0);
  }
}

TEST(StoreConnections, VisitSamplesSkipsWindowsOutsideTheRangeAndStopsWhenAsked) {
  Store store(":memory:");
  const auto run = run_with_chunks(store);
  std::vector<std::int64_t> firsts;
  store.visit_samples(
      run, {"a"},
      [&](const SampleWindow& w) {
        firsts.push_back(w.first_sample);
        return true;
      },
      5, 11);
  EXPECT_EQ(firsts, (std::vector<std::int64_t>{4}));  // 12..15 begins after sample 11
  firsts.clear();
  store.visit_samples(run, {"a"}, [&](const SampleWindow& w) {
    firsts.push_back(w.first_sample);
    return false;
  });
  EXPECT_EQ(firsts, (std::vector<std::int64_t>{0}));
}

TEST(StoreConnections, VisitSamplesRefusesChannelsThatDoNotLineUp) {
  Store store(":memory:");
  const auto run = run_with_chunks(store);
  store.write_chunks({{run, "c", 0, 1, 1e-3, ramp(1, 4)}});  // chunk 0 of c starts at 1, not 0
  try {
    store.visit_samples(run, {"a", "c"}, [](const SampleWindow&) { return true; });
    FAIL() << "no error";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("channel c does not line up with a"), std::string::npos)
        << e.what();
  }
}

// An export visiting a run must hold neither the writer nor a read connection while its
// consumer works: the recorder writes and the API reads from inside the visit.
TEST(StoreConnections, AVisitBlocksNeitherTheWriterNorOtherReaders) {
  test::TempDir dir;
  Store store(dir.file("lab.db"));
  const auto run = run_with_chunks(store);
  const auto other = *store.start_experiment(store.add_experiment({"step", "{}", "", {}}), {});
  std::int64_t k = 0;
  store.visit_samples(run, {"a", "b"}, [&](const SampleWindow&) {
    store.write_chunks({{other, "a", k, 4 * k, 1e-3, ramp(4 * k, 4)}});
    ++k;
    EXPECT_EQ(store.chunks(other, "a").size(), static_cast<std::size_t>(k));  // read at once
    return true;
  });
  EXPECT_EQ(k, 3);
}

// Readers on their own connections see every committed write, from any number of threads,
// while the writer goes on writing.
TEST(StoreConnections, ConcurrentReadersSeeCommittedWrites) {
  test::TempDir dir;
  Store store(dir.file("lab.db"));
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  constexpr std::int64_t kChunks = 200;
  std::atomic<std::int64_t> written{0};
  std::atomic<int> errors{0};
  std::vector<std::thread> readers;
  readers.reserve(6);
  for (int t = 0; t < 6; ++t) {
    readers.emplace_back([&] {
      std::size_t seen = 0;
      while (seen < static_cast<std::size_t>(kChunks)) {
        const std::int64_t before = written.load();
        const std::size_t now = store.chunks(run, "a").size();
        if (now < static_cast<std::size_t>(before) || now < seen) ++errors;
        seen = now;
        (void)store.experiment(e);
      }
    });
  }
  for (std::int64_t k = 0; k < kChunks; ++k) {
    store.write_chunks({{run, "a", k, k, 1e-3, {static_cast<double>(k)}}});
    written = k + 1;
  }
  for (auto& r : readers) r.join();
  EXPECT_EQ(errors.load(), 0);
}

TEST(StoreConnections, ARunsPeriodIsStoredWithTheRun) {
  Store store(":memory:");
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  EXPECT_EQ(store.run(run).info.period_s, 0.0);  // not known yet
  store.update_run(run, {"{}", "", "v", 1, 250e-6});
  EXPECT_EQ(store.run(run).info.period_s, 250e-6);
}

// The end of a run is one transaction: when its last part (the state and its event) cannot be
// written, its metrics, timing and trip are not written either.
TEST(StoreConnections, FinishRunWritesAllOrNothing) {
  Store store(":memory:");
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  const RunResults results{R"({"m": 1})", TimingRecord{10, 0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 0, {}},
                           TripRecord{0, "estop", 7, 0.0, {}}};
  const auto pages = store.page_count();
  store.set_writer_pragma("max_page_count", pages + 2);
  const std::string huge(1 << 20, 'x');  // the state's message cannot fit in two pages
  EXPECT_THROW(store.finish_run(e, run, results, S::tripped, huge), StoreError);
  EXPECT_FALSE(store.metrics(run).has_value());
  EXPECT_FALSE(store.timing(run).has_value());
  EXPECT_TRUE(store.trips(run).empty());
  EXPECT_EQ(store.experiment(e).status, S::running);

  store.set_writer_pragma("max_page_count", 1 << 30);
  EXPECT_TRUE(store.finish_run(e, run, results, S::tripped, "estop"));
  EXPECT_EQ(store.metrics(run), R"({"m": 1})");
  EXPECT_EQ(store.timing(run)->ticks, 10u);
  EXPECT_EQ(store.trips(run).at(0).run_id, run);
  EXPECT_EQ(store.experiment(e).status, S::tripped);
  EXPECT_FALSE(store.run(run).finished_at.empty());
  // Already final: the results are written, the state is not.
  EXPECT_FALSE(store.finish_run(e, run, {}, S::completed, ""));
  EXPECT_EQ(store.experiment(e).status, S::tripped);
}

TEST(StoreConnections, ErrorsNameTheDatabase) {
  test::TempDir dir;
  const std::string path = dir.file("lab.db");
  Store store(path);
  try {
    store.write_chunks({{424242, "a", 0, 0, 1e-3, {1.0}}});  // no such run: foreign key
    FAIL() << "no error";
  } catch (const SQLite::Exception& e) {
    EXPECT_NE(std::string(e.what()).find("database " + path + ": "), std::string::npos) << e.what();
  }
  store.set_writer_pragma("query_only", 1);
  try {
    store.set_setting("k", "v");
    FAIL() << "no error";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(store.set_writer_pragma("journal_mode", 0), std::invalid_argument);
}

TEST(StoreConnections, ACorruptDatabaseIsRefusedAtOpenNamingItsPath) {
  test::TempDir dir;
  const std::string path = dir.file("lab.db");
  {
    Store store(path);
    for (int i = 0; i < 200; ++i) {
      store.add_experiment({"step", std::string(2000, static_cast<char>('a' + i % 26)), "", {}});
    }
  }  // the last connection closed: everything is in the main file
  ASSERT_GT(std::filesystem::file_size(path), 40u * 4096u);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff{20} * 4096);
    const std::string garbage(4096, '\x5a');
    f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  try {
    Store store(path);
    FAIL() << "a corrupt database was opened";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("corrupt"), std::string::npos) << what;
  }
}

TEST(StoreConnections, FreeBytesIsTheFilesystemsAndNoneInMemory) {
  test::TempDir dir;
  Store file(dir.file("lab.db"));
  ASSERT_TRUE(file.free_bytes().has_value());
  EXPECT_GT(*file.free_bytes(), 0u);
  Store memory(":memory:");
  EXPECT_FALSE(memory.free_bytes().has_value());
}

TEST(DatabaseLock, ASecondHolderIsRefusedNamingTheFirstsPid) {
  test::TempDir dir;
  const std::string path = dir.file("lab.db");
  {
    const DatabaseLock first(path);
    // A second process (the lock is per open file, so a second open in this process would
    // conflict too; a child is what a second daemon is).
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const pid_t child = ::fork();
    if (child == 0) {
      std::string message;
      try {
        const DatabaseLock second(path);
        message = "taken";
      } catch (const std::runtime_error& e) {
        message = e.what();
      }
      (void)!::write(pipe_fds[1], message.data(), message.size());
      ::_exit(0);
    }
    ::close(pipe_fds[1]);
    std::string message;
    char buf[512];
    for (ssize_t n = 0; (n = ::read(pipe_fds[0], buf, sizeof buf)) > 0;) message.append(buf, n);
    ::close(pipe_fds[0]);
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_NE(message.find("PID " + std::to_string(::getpid())), std::string::npos) << message;
    EXPECT_NE(message.find(path), std::string::npos) << message;
  }
  const DatabaseLock again(path);  // released with its holder
  EXPECT_EQ(again.path(), path + ".lock");
}

}  // namespace
}  // namespace jointrig::db
