#include "web/sample_stream.hpp"

#include <unistd.h>

#include <algorithm>
#include <boost/json.hpp>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "web/json_text.hpp"

namespace jointrig::web {

namespace json = boost::json;

CsvSampleStream::CsvSampleStream(std::unique_ptr<SampleSource> source)
    : source_(std::move(source)) {
  const auto& names = source_->header().channels;
  own_time_ = std::find(names.begin(), names.end(), "t_s") != names.end();
}

bool CsvSampleStream::next(std::string& out) {
  // The formatting is samples_csv()'s, line for line.
  std::ostringstream text;
  text.precision(17);
  const std::string sep = own_time_ ? "" : ",";
  if (!header_done_) {
    const auto& names = source_->header().channels;
    if (!own_time_) text << "t_s";
    for (std::size_t c = 0; c < names.size(); ++c) text << (c == 0 ? sep : ",") << names[c];
    text << "\n";
    header_done_ = true;
    out += text.str();
    return true;
  }
  const std::size_t rows = source_->read(std::nullopt, row_, block_);
  if (rows == 0) return false;
  for (std::size_t i = 0; i < rows; ++i) {
    if (!own_time_) {
      text << static_cast<double>(block_.first_index + i * block_.decimate) * block_.period_s;
    }
    for (std::size_t c = 0; c < block_.columns.size(); ++c) {
      text << (c == 0 ? sep : ",") << block_.columns[c][i];
    }
    text << "\n";
  }
  row_ += rows;
  out += text.str();
  return true;
}

JsonSampleStream::JsonSampleStream(std::unique_ptr<SampleSource> source)
    : source_(std::move(source)) {
  const auto& names = source_->header().channels;
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(c), names[c]) ==
        names.begin() + static_cast<std::ptrdiff_t>(c)) {
      channels_.push_back(c);
    }
  }
}

bool JsonSampleStream::next(std::string& out) {
  const SampleSet& h = source_->header();
  if (pass_ == 0) {
    out += "{\"period_s\":";
    append_json(out, json::value(h.period_s));
    out += ",\"decimate\":";
    append_json(out, json::value(h.decimate));
    out += ",\"first_index\":";
    append_json(out, json::value(h.first_index));
    out += ",\"t_s\":[";
    pass_ = 1;
    row_ = 0;
    return true;
  }
  const std::size_t channel_pass = pass_ - 2;  // pass_ >= 2: channels_[channel_pass]
  if (pass_ >= 2 + channels_.size()) {
    out += "}}";
    return false;
  }
  // The times come with the first channel's rows (every channel has the same rows).
  const bool times = pass_ == 1;
  std::size_t rows = 0;
  if (!channels_.empty()) {
    rows = source_->read(times ? channels_.front() : channels_[channel_pass], row_, block_);
  }
  for (std::size_t i = 0; i < rows; ++i) {
    if (row_ + i > 0) out += ',';
    if (times) {
      append_json(out, json::value(static_cast<double>(block_.first_index + i * block_.decimate) *
                                   block_.period_s));
    } else {
      append_json(out, json::value(block_.columns.front()[i]));
    }
  }
  row_ += rows;
  if (rows > 0) return true;
  // This pass is over: close its array, open the next one.
  out += times ? "],\"channels\":{" : "]";
  ++pass_;
  row_ = 0;
  if (pass_ < 2 + channels_.size()) {
    if (pass_ > 2) out += ',';
    append_json(out, json::value(h.channels[channels_[pass_ - 2]]));
    out += ":[";
  }
  return true;
}

FileBodyStream::FileBodyStream(int fd) : fd_(fd) {}

FileBodyStream::~FileBodyStream() {
  if (fd_ >= 0) ::close(fd_);
}

bool FileBodyStream::next(std::string& out) {
  const std::size_t at = out.size();
  out.resize(at + kPartBytes);
  ssize_t n = 0;
  do {
    n = ::read(fd_, out.data() + at, kPartBytes);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    out.resize(at);
    throw std::runtime_error(std::string("download: read failed: ") + std::strerror(errno));
  }
  out.resize(at + static_cast<std::size_t>(n));
  return n > 0;
}

}  // namespace jointrig::web
