#pragma once
// HDF5 export of one experiment's samples, for h5py, pandas (through h5py), MATLAB's h5read and
// every other HDF5 reader (HDF5's C++ API, libhdf5-dev). The daemon's
// GET /api/v1/experiments/{id}/samples?format=hdf5, `jointrig fetch --format hdf5` and
// `jointrig run --hdf5 FILE` write the same layout; for one plan the daemon's and the offline
// run's channels hold the same samples, bit for bit.
//
// Layout ("format" = "jointrig-samples", "format_version" = 1):
//   /<channel>      one float64 dataset per recorded channel, shape [samples], in SI units:
//                   chunked (8192 samples), byte-shuffled and deflate-compressed (level 4);
//                   attribute "units" ("N m", "rad/s", "rad/s^2", "A", "rad", "s"; "1" for a
//                   0/1 flag; the controller's reference unit for "ref"; "" where unknown).
//                   Sample k of every channel is at t = (first_sample + k * decimate) * period_s;
//                   the "t_s" channel holds that time [s]. A stored gap reads as NaN.
//   /gains/<name>   one scalar float64 dataset per designed gain, attribute "units".
//   /timing         attributes: ticks, overruns, wakeup_latency_{p50,p99,p999,max}_us,
//                   compute_{p50,p99,p999,max}_us, recorded_frames, dropped_frames (the run's
//                   RunTiming of web/API.md; absent offline, where nothing is paced).
//   / attributes    format, format_version, experiment_id (the daemon's; absent offline), type,
//                   name, status, controller, plan (the plan, JSON text), profile,
//                   profile_snapshot (the profile as the run used it, JSON text), software_version
//                   (of what ran), exported_by (of what wrote the file), seed, period_s (the
//                   control period Ts [s]), decimate, sample_period_s (= decimate * period_s),
//                   sample_rate_Hz, first_sample, samples (rows), channels (the datasets' names,
//                   in recording order), created_at, started_at, finished_at (ISO 8601, when
//                   known), and as JSON text: metrics, trip ("null" when none), and verdict,
//                   expectations and warnings where the experiment has them.
// Strings are variable-length UTF-8.
//
// Never called from the tick: an export runs on an HTTP worker or the command line. Exports run
// one at a time (a process-wide lock): each is CPU-bound (deflate), and the daemon's machine also
// runs the real-time loop.

#include <boost/json.hpp>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace jointrig {

struct ExperimentPlan;
struct ExperimentResult;
struct RigProfile;

/// The unit of a recorded channel from its name's suffix (see above); `reference_unit` is the
/// unit of the "ref" channel.
std::string channel_unit(const std::string& channel, const std::string& reference_unit);

/// The unit in "tau_s^ref [N m]" (a Design's reference): "N m"; "" when it names none.
std::string unit_in_brackets(const std::string& text);

/// What the file says about the run, besides its samples.
struct Hdf5RunInfo {
  /// The Experiment document of web/API.md: its id, type, status, plan, run (seed,
  /// software_version, gains, profile, period_s, timing), metrics, trip, verdict, expectations,
  /// warnings and times; missing members are left out of the file.
  boost::json::object experiment;
  std::string profile_snapshot;  ///< JSON text; "" leaves it out
  std::string reference_unit;    ///< of the "ref" channel
  std::string exported_by;       ///< software version of the writer
  /// Unit of each gain in experiment.run.gains ("" where unknown).
  std::vector<std::pair<std::string, std::string>> gain_units;
};

/// Writes one file: create it, append rows in time order, finish. The file is complete only
/// after finish(); a writer destroyed before removes its file. Memory is bounded whatever the
/// length: one chunk per channel is pending, chunks are written whole into the extendible
/// datasets, and there is no chunk cache. The daemon feeds it from the store through the reader
/// of its JSON and CSV downloads (daemon/service/lab_service.cpp). Throws std::runtime_error
/// (naming the file) on any HDF5 or I/O error.
class Hdf5SampleWriter {
 public:
  static constexpr std::size_t kChunkSamples = 8192;
  static constexpr unsigned kDeflateLevel = 4;

  /// `channels` in the order of the columns given to append(); `period_s` the control period;
  /// `first_sample` and `decimate` place the rows in time.
  Hdf5SampleWriter(const std::filesystem::path& file, std::vector<std::string> channels,
                   double period_s, std::uint64_t first_sample, std::size_t decimate,
                   const Hdf5RunInfo& info);
  ~Hdf5SampleWriter();
  Hdf5SampleWriter(const Hdf5SampleWriter&) = delete;
  Hdf5SampleWriter& operator=(const Hdf5SampleWriter&) = delete;

  /// Appends rows: columns[c] are channel c's next samples (all of one length).
  void append(const std::vector<std::span<const double>>& columns);
  /// Writes the last rows and the row count, and closes the file.
  void finish();
  [[nodiscard]] std::uint64_t rows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `jointrig run --hdf5 FILE`: the offline run's samples, every channel of every tick (a
/// ke_sweep's points one after the other, as the daemon stores them), with what the daemon's file
/// says of the same plan but its id, times and timing. `plan_json` is the plan as read;
/// `document` is result_document()'s (its metrics, and verdict where it has one).
void write_result_hdf5(const std::filesystem::path& file, const boost::json::value& plan_json,
                       const ExperimentPlan& plan, const RigProfile& profile,
                       const ExperimentResult& result, const boost::json::object& document,
                       const std::string& software_version);

/// The unit of each gain of `controller`'s design (design_unit; "" where it has none).
std::vector<std::pair<std::string, std::string>> gain_units(
    const std::string& controller, const std::vector<std::pair<std::string, double>>& gains);

}  // namespace jointrig
