// Crash safety: a child process writes chunks in transactions and is SIGKILLed mid-run; the
// database must reopen sound, with every chunk the child had committed intact.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cstring>

#include "db/store.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig::db {
namespace {

constexpr std::size_t kChunkSamples = 2048;
const char* const kChannels[] = {"theta_m_rad", "iq_A", "tau_s_Nm"};

// Deterministic content of chunk `k` of channel `c`.
std::vector<double> chunk_data(std::int64_t k, std::size_t c) {
  std::vector<double> v(kChunkSamples);
  for (std::size_t i = 0; i < kChunkSamples; ++i) {
    v[i] = std::bit_cast<double>(0x3FF0000000000000ull ^
                                 (static_cast<std::uint64_t>(k) << 24 ^ c << 16 ^ i));
  }
  return v;
}

// Child: writes chunk after chunk, each batch (all channels) in one transaction, and reports
// each committed index through the pipe. Never returns.
[[noreturn]] void writer(const std::string& path, std::int64_t run, int fd) {
  try {
    Store store(path);
    for (std::int64_t k = 0;; ++k) {
      std::vector<SampleChunk> batch;
      for (std::size_t c = 0; c < 3; ++c) {
        batch.push_back({run, kChannels[c], k, k * static_cast<std::int64_t>(kChunkSamples), 125e-6,
                         chunk_data(k, c)});
      }
      store.write_chunks(batch);
      if (write(fd, &k, sizeof k) != sizeof k) _exit(3);
    }
  } catch (...) {
    _exit(2);
  }
}

TEST(StoreCrash, KilledWriterLeavesASoundDatabaseWithEveryCommittedChunk) {
  test::TempDir dir;
  const std::string path = dir.file("crash.db");
  std::int64_t run = 0;
  {
    Store store(path);
    run = *store.start_experiment(store.add_experiment({"step", "{}", "", {}}), {});
  }
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(fds[0]);
    writer(path, run, fds[1]);
  }
  close(fds[1]);
  std::int64_t committed = -1;
  for (int n = 0; n < 40; ++n) {
    std::int64_t k = 0;
    ASSERT_EQ(read(fds[0], &k, sizeof k), static_cast<ssize_t>(sizeof k)) << "writer died";
    committed = k;
  }
  kill(child, SIGKILL);  // mid-run: it is writing the next batch
  int status = 0;
  waitpid(child, &status, 0);
  // The writer ran on while we read: the last index it reported is what it had committed.
  for (std::int64_t k = 0; read(fds[0], &k, sizeof k) == static_cast<ssize_t>(sizeof k);) {
    committed = k;
  }
  close(fds[0]);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_EQ(WTERMSIG(status), SIGKILL);

  Store store(path);
  EXPECT_EQ(store.integrity_check(), "ok");
  for (std::size_t c = 0; c < 3; ++c) {
    const auto chunks = store.chunks(run, kChannels[c]);
    // Everything reported committed is there; at most the batch in flight beyond it.
    ASSERT_GE(static_cast<std::int64_t>(chunks.size()), committed + 1) << kChannels[c];
    ASSERT_LE(static_cast<std::int64_t>(chunks.size()), committed + 2) << kChannels[c];
    for (const auto& chunk : chunks) {
      const auto expected = chunk_data(chunk.chunk_index, c);
      ASSERT_EQ(chunk.data.size(), expected.size());
      EXPECT_EQ(std::memcmp(chunk.data.data(), expected.data(), expected.size() * 8), 0)
          << kChannels[c] << " chunk " << chunk.chunk_index;
      EXPECT_EQ(chunk.first_sample, chunk.chunk_index * static_cast<std::int64_t>(kChunkSamples));
    }
  }
  // All channels committed together: the same number of chunks in each.
  EXPECT_EQ(store.chunks(run, "iq_A").size(), store.chunks(run, "tau_s_Nm").size());
}

}  // namespace
}  // namespace jointrig::db
