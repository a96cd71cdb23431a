#pragma once
// What the web side needs from the lab, as an interface that the daemon implements over its
// scheduler, store, rig and analysis. Every method may throw ApiError (400 naming the field,
// 404, 409); values cross as JSON so that the web side knows nothing of the daemon's types.

#include <algorithm>
#include <boost/json/value.hpp>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "web/api_error.hpp"
#include "web/json_text.hpp"

namespace jointrig::web {

class BodyStream;  // web/router.hpp

struct ListQuery {
  std::optional<std::string> status;  ///< queued, running, completed, ...
  std::optional<std::string> type;    ///< step, backdrive, ...
  std::size_t limit = 50;
  std::size_t offset = 0;
};

struct SampleQuery {
  std::vector<std::string> channels;  ///< empty: all
  std::optional<double> t0_s;         ///< window start [s]
  std::optional<double> t1_s;         ///< window end [s]
  std::size_t decimate = 1;           ///< keep every n-th sample
};

/// Samples of one run: time base and one column per channel.
struct SampleSet {
  double period_s = 0.0;          ///< Ts of the recorded samples (before decimation)
  std::uint64_t first_index = 0;  ///< sample index of the first row
  std::size_t decimate = 1;
  std::vector<std::string> channels;
  std::vector<std::vector<double>> columns;  ///< columns[c][row]
};

/// A run's samples, read a block of rows at a time: a download streams them.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  /// Period, decimation, first sample index and channel names; no columns.
  [[nodiscard]] virtual const SampleSet& header() const = 0;
  /// The rows from row `row` on (row 0 is the header's first_index) of one channel (an index
  /// into header().channels) or, with nullopt, of all: fills `block` (channels, first_index,
  /// one column per channel) and returns its number of rows, 0 when none remain. Throws like
  /// LabApi's methods.
  virtual std::size_t read(std::optional<std::size_t> channel, std::size_t row,
                           SampleSet& block) = 0;
};

/// A SampleSource over samples already in memory, `rows_per_read` rows a read.
class MemorySampleSource : public SampleSource {
 public:
  explicit MemorySampleSource(SampleSet samples, std::size_t rows_per_read = 4096)
      : all_(std::move(samples)), rows_per_read_(std::max<std::size_t>(1, rows_per_read)) {
    header_ = all_;
    header_.columns.clear();
  }
  [[nodiscard]] const SampleSet& header() const override { return header_; }
  std::size_t read(std::optional<std::size_t> channel, std::size_t row, SampleSet& block) override {
    block = header_;
    block.first_index = all_.first_index + row * all_.decimate;
    const std::size_t rows = all_.columns.empty() ? 0 : all_.columns.front().size();
    const std::size_t end = std::min(rows, row + rows_per_read_);
    const auto slice = [&](std::size_t c) {
      const auto& col = all_.columns.at(c);
      return row >= end ? std::vector<double>{}
                        : std::vector<double>(col.begin() + static_cast<std::ptrdiff_t>(row),
                                              col.begin() + static_cast<std::ptrdiff_t>(end));
    };
    if (channel) {
      block.channels = {all_.channels.at(*channel)};
      block.columns = {slice(*channel)};
    } else {
      for (std::size_t c = 0; c < all_.columns.size(); ++c) block.columns.push_back(slice(c));
    }
    return row >= end ? 0 : end - row;
  }

 private:
  SampleSet all_;
  SampleSet header_;
  std::size_t rows_per_read_;
};

class LabApi {
 public:
  virtual ~LabApi() = default;

  virtual boost::json::value health() = 0;
  virtual boost::json::value rig() = 0;

  virtual boost::json::value submit(const boost::json::value& plan, const std::string& who) = 0;
  virtual boost::json::value list(const ListQuery& query) = 0;
  /// list() as the response body; an implementation may answer from a cache of unchanged data.
  virtual std::string list_body(const ListQuery& query) { return json_text(list(query)); }
  virtual boost::json::value get(std::int64_t id) = 0;
  virtual boost::json::value cancel(std::int64_t id, const std::string& who) = 0;
  virtual boost::json::value abort(std::int64_t id, const std::string& who) = 0;
  virtual boost::json::value rerun(std::int64_t id, const std::string& who) = 0;

  virtual boost::json::value queue() = 0;
  virtual boost::json::value pause(const std::string& who) = 0;
  virtual boost::json::value resume(const std::string& who) = 0;
  virtual boost::json::value move(std::int64_t id, std::size_t position,
                                  const std::string& who) = 0;

  virtual SampleSet samples(std::int64_t id, const SampleQuery& query) = 0;
  /// The same samples as an HDF5 file (daemon/results/hdf5_export.hpp: one dataset per
  /// channel, the plan, gains, units, profile, software version and timing as attributes),
  /// written before this returns (errors are thrown, before any byte is sent) and streamed from
  /// the file a slice at a time.
  virtual std::shared_ptr<BodyStream> samples_hdf5(std::int64_t id, const SampleQuery& query) {
    (void)id;
    (void)query;
    throw ApiError::bad_request("format hdf5 is not available here", "format");
  }
  /// The same samples as a source that a download reads a block at a time; checks the query
  /// as samples() does. The default reads samples() whole.
  virtual std::unique_ptr<SampleSource> open_samples(std::int64_t id, const SampleQuery& query) {
    return std::make_unique<MemorySampleSource>(samples(id, query));
  }
  virtual boost::json::value metrics(std::int64_t id) = 0;
  virtual boost::json::value frf(std::int64_t id) = 0;

  /// kind: design, bode, margins, poles, drivability, robustness, ke-boundary; params: the
  /// request body of API.md (the fields of `jointrig analyze`).
  virtual boost::json::value analysis(const std::string& kind,
                                      const boost::json::object& params) = 0;
  /// The plan JSON Schema (for the dashboard's generated form).
  virtual boost::json::value plan_schema() = 0;

  virtual boost::json::value estop(const std::string& who) = 0;
  virtual boost::json::value reset(const std::string& who) = 0;
  /// The bring-up check of a CAN rig (API.md "Rig check"); params: the request body
  /// ({pulse_fraction, pulse_s}, both optional). Not every lab has one.
  virtual boost::json::value rig_check(const boost::json::object& params, const std::string& who) {
    (void)params;
    (void)who;
    throw ApiError::not_found("the rig check is not available here");
  }

  virtual boost::json::value tokens() = 0;
  virtual boost::json::value create_token(const std::string& name, const std::string& role) = 0;
  virtual boost::json::value revoke_token(const std::string& name) = 0;

  // Joints and their acceptance (issue 14; web/API.md "Joints", "Acceptance"). The defaults
  // answer 404: a lab without the acceptance side.
  virtual boost::json::value joints() { return unavailable(); }
  virtual boost::json::value create_joint(const boost::json::object& body, const std::string& who) {
    (void)body;
    (void)who;
    return unavailable();
  }
  virtual boost::json::value joint(const std::string& serial) {
    (void)serial;
    return unavailable();
  }
  virtual boost::json::value update_joint(const std::string& serial,
                                          const boost::json::object& body, const std::string& who) {
    (void)serial;
    (void)body;
    (void)who;
    return unavailable();
  }
  virtual boost::json::value delete_joint(const std::string& serial, const std::string& who) {
    (void)serial;
    (void)who;
    return unavailable();
  }
  virtual boost::json::value calibrations(const std::string& serial) {
    (void)serial;
    return unavailable();
  }
  virtual boost::json::value add_calibration(const std::string& serial,
                                             const boost::json::object& body,
                                             const std::string& who) {
    (void)serial;
    (void)body;
    (void)who;
    return unavailable();
  }
  /// `golden`: the golden units' serials (empty: no comparison).
  virtual boost::json::value joint_history(const std::string& serial,
                                           const std::vector<std::string>& golden) {
    (void)serial;
    (void)golden;
    return unavailable();
  }
  virtual boost::json::value recipes() { return unavailable(); }
  virtual boost::json::value submit_acceptance(const boost::json::object& body,
                                               const std::string& who) {
    (void)body;
    (void)who;
    return unavailable();
  }
  /// `serial`: of one joint (empty: all).
  virtual boost::json::value acceptances(const std::string& serial) {
    (void)serial;
    return unavailable();
  }
  virtual boost::json::value acceptance(std::int64_t id) {
    (void)id;
    return unavailable();
  }
  /// The report as NDJSON text (one record a line), from the stored records.
  virtual std::string acceptance_report(std::int64_t id) {
    (void)id;
    unavailable();
    return {};
  }
  /// The certificate (HTML) rendered from the stored records.
  virtual std::string acceptance_certificate(std::int64_t id) {
    (void)id;
    unavailable();
    return {};
  }

 private:
  [[noreturn]] static boost::json::value unavailable() {
    throw ApiError::not_found("joints and acceptance are not available here");
  }
};

}  // namespace jointrig::web
