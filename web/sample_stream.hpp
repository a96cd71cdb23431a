#pragma once
// Sample downloads streamed a block of rows at a time (GET /api/v1/experiments/{id}/samples):
// the bytes are exactly those of samples_csv() and json_text(samples_json()) over the whole
// run, without the whole run in memory. JSON is column-major ("t_s", then each channel), so it
// takes one pass over the store per channel (the first one also gives the times).

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "web/lab_api.hpp"
#include "web/router.hpp"

namespace jointrig::web {

/// samples_csv()'s text, a block at a time.
class CsvSampleStream : public BodyStream {
 public:
  explicit CsvSampleStream(std::unique_ptr<SampleSource> source);
  bool next(std::string& out) override;

 private:
  std::unique_ptr<SampleSource> source_;
  bool own_time_;  // the run recorded its own "t_s": no time column is added
  bool header_done_ = false;
  std::size_t row_ = 0;
  SampleSet block_;
};

/// json_text(samples_json())'s text, a block at a time.
class JsonSampleStream : public BodyStream {
 public:
  explicit JsonSampleStream(std::unique_ptr<SampleSource> source);
  bool next(std::string& out) override;

 private:
  std::unique_ptr<SampleSource> source_;
  std::vector<std::size_t> channels_;  // header channel indices, each name once (object keys)
  std::size_t pass_ = 0;               // 0: before "t_s"; 1: "t_s"; 2 + k: channels_[k]
  std::size_t row_ = 0;
  SampleSet block_;
};

/// An open file's bytes, 64 kB a part, from its start; closes the file when destroyed. The
/// file may already be unlinked (a temporary export: it is gone once the download ends or
/// breaks). Throws std::runtime_error on a read error.
class FileBodyStream : public BodyStream {
 public:
  static constexpr std::size_t kPartBytes = std::size_t{64} * 1024;
  /// Takes ownership of `fd`, open for reading.
  explicit FileBodyStream(int fd);
  ~FileBodyStream() override;
  FileBodyStream(const FileBodyStream&) = delete;
  FileBodyStream& operator=(const FileBodyStream&) = delete;
  bool next(std::string& out) override;

 private:
  int fd_;
};

}  // namespace jointrig::web
