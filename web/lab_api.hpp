#pragma once
// What the web side needs from the lab, as an interface that the daemon implements over its
// scheduler, store, rig and analysis. Every method may throw ApiError (400 naming the field,
// 404, 409); values cross as JSON so that the web side knows nothing of the daemon's types.

#include <boost/json/value.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "web/api_error.hpp"
#include "web/json_text.hpp"

namespace jointrig::web {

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
  /// The same samples as an HDF5 file's bytes (daemon/hdf5_export.hpp: one dataset per channel,
  /// the plan, gains, units, profile, software version and timing as attributes).
  virtual std::string samples_hdf5(std::int64_t id, const SampleQuery& query) {
    (void)id;
    (void)query;
    throw ApiError::bad_request("format hdf5 is not available here", "format");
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

  virtual boost::json::value tokens() = 0;
  virtual boost::json::value create_token(const std::string& name, const std::string& role) = 0;
  virtual boost::json::value revoke_token(const std::string& name) = 0;
};

}  // namespace jointrig::web
