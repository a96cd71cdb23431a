// How long an API read (Store::experiment) takes while a recorder-like writer commits chunk
// batches (3 channels x 4096 samples each, back to back) into a file database. Prints the read
// latency percentiles and the writer's batch count. Run:
//   build/release/tests/bench/jointrig_store_read_latency [database path] [seconds]

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "db/store.hpp"

int main(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  const std::string path = argc > 1 ? argv[1] : "/tmp/jointrig-store-read-latency.db";
  const int seconds = argc > 2 ? std::stoi(argv[2]) : 3;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  jointrig::db::Store store(path);
  const auto experiment = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(experiment, {});
  std::atomic<bool> stop{false};
  std::atomic<long> batches{0};
  std::thread writer([&] {
    const std::vector<double> data(4096, 1.0);
    for (std::int64_t k = 0; !stop; ++k) {
      store.write_chunks({{run, "a", k, 4096 * k, 1e-4, data},
                          {run, "b", k, 4096 * k, 1e-4, data},
                          {run, "c", k, 4096 * k, 1e-4, data}});
      ++batches;
    }
  });
  std::vector<double> us;
  const auto end = Clock::now() + std::chrono::seconds(seconds);
  while (Clock::now() < end) {
    const auto t0 = Clock::now();
    (void)store.experiment(experiment);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  stop = true;
  writer.join();
  std::sort(us.begin(), us.end());
  const auto p = [&](double q) {
    return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))];
  };
  std::printf("reads %zu  p50 %.1f us  p99 %.1f us  max %.1f us  | writer batches %ld in %d s\n",
              us.size(), p(0.5), p(0.99), us.back(), batches.load(), seconds);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  return 0;
}
