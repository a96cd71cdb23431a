#include "daemon/results/hdf5_export.hpp"

#include <H5Cpp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "daemon/engine/daemon_runner.hpp"
#include "daemon/engine/experiment_run.hpp"
#include "daemon/plan/design_document.hpp"
#include "rigs/profile/profile.hpp"
#include "web/json_text.hpp"

namespace jointrig {

namespace json = boost::json;

namespace {

// Exports run one at a time (hdf5_export.hpp).
std::mutex& export_mutex() {
  static std::mutex m;
  return m;
}

H5::StrType utf8_string() {
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  return t;
}

void string_attribute(H5::H5Object& on, const std::string& name, const std::string& value) {
  const H5::StrType t = utf8_string();
  H5::Attribute a = on.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  a.write(t, value);
}

void double_attribute(H5::H5Object& on, const std::string& name, double value) {
  H5::Attribute a =
      on.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_DOUBLE, &value);
}

void int_attribute(H5::H5Object& on, const std::string& name, std::int64_t value) {
  H5::Attribute a = on.createAttribute(name, H5::PredType::NATIVE_INT64, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_INT64, &value);
}

void uint_attribute(H5::H5Object& on, const std::string& name, std::uint64_t value) {
  H5::Attribute a =
      on.createAttribute(name, H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_UINT64, &value);
}

void strings_attribute(H5::H5Object& on, const std::string& name,
                       const std::vector<std::string>& values) {
  const H5::StrType t = utf8_string();
  const hsize_t n = values.size();
  std::vector<const char*> pointers;
  pointers.reserve(values.size());
  for (const auto& v : values) pointers.push_back(v.c_str());
  H5::Attribute a = on.createAttribute(name, t, H5::DataSpace(1, &n));
  a.write(t, pointers.data());
}

// A member as text, or nothing when it is missing or not of that kind.
const json::value* member(const json::object& o, const char* key) {
  return o.if_contains(key);
}

void text_member(H5::H5Object& on, const json::object& o, const char* key,
                 const char* as = nullptr) {
  const auto* v = member(o, key);
  if (v != nullptr && v->is_string())
    string_attribute(on, as ? as : key, std::string(v->as_string()));
}

// A member as JSON text ("null" for null), left out when missing.
void json_member(H5::H5Object& on, const json::object& o, const char* key) {
  if (const auto* v = member(o, key); v != nullptr) string_attribute(on, key, json_text(*v));
}

double number_of(const json::value& v) {
  if (v.is_double()) return v.get_double();
  if (v.is_int64()) return static_cast<double>(v.get_int64());
  if (v.is_uint64()) return static_cast<double>(v.get_uint64());
  return std::nan("");
}

void write_metadata(H5::H5File& file, const Hdf5RunInfo& info,
                    const std::vector<std::string>& channels, double period_s,
                    std::uint64_t first_sample, std::size_t decimate) {
  const json::object& e = info.experiment;
  string_attribute(file, "format", "jointrig-samples");
  int_attribute(file, "format_version", 1);
  if (const auto* id = member(e, "id"); id != nullptr && id->is_int64()) {
    int_attribute(file, "experiment_id", id->as_int64());
  }
  text_member(file, e, "type");
  text_member(file, e, "status");
  if (const auto* plan = member(e, "plan"); plan != nullptr && plan->is_object()) {
    text_member(file, plan->as_object(), "name");
    if (const auto* c = member(plan->as_object(), "controller"); c != nullptr && c->is_object()) {
      text_member(file, c->as_object(), "type", "controller");
    }
  }
  json_member(file, e, "plan");
  for (const char* t : {"created_at", "started_at", "finished_at"}) text_member(file, e, t);
  json_member(file, e, "metrics");
  if (const auto* trip = member(e, "trip"); trip != nullptr) {
    string_attribute(file, "trip", json_text(*trip));
  } else {
    string_attribute(file, "trip", "null");
  }
  for (const char* k : {"verdict", "expectations", "warnings"}) json_member(file, e, k);
  if (!info.profile_snapshot.empty()) {
    string_attribute(file, "profile_snapshot", info.profile_snapshot);
  }
  if (!info.exported_by.empty()) string_attribute(file, "exported_by", info.exported_by);
  double_attribute(file, "period_s", period_s);
  uint_attribute(file, "decimate", decimate);
  const double sample_period_s = period_s * static_cast<double>(decimate);
  double_attribute(file, "sample_period_s", sample_period_s);
  double_attribute(file, "sample_rate_Hz", 1.0 / sample_period_s);
  uint_attribute(file, "first_sample", first_sample);
  strings_attribute(file, "channels", channels);

  const auto* run_value = member(e, "run");
  if (run_value == nullptr || !run_value->is_object()) return;
  const json::object& run = run_value->as_object();
  text_member(file, run, "profile");
  text_member(file, run, "software_version");
  if (const auto* seed = member(run, "seed"); seed != nullptr) {
    if (seed->is_uint64()) uint_attribute(file, "seed", seed->as_uint64());
    if (seed->is_int64() && seed->as_int64() >= 0) {
      uint_attribute(file, "seed", static_cast<std::uint64_t>(seed->as_int64()));
    }
  }
  if (const auto* gains = member(run, "gains"); gains != nullptr && gains->is_object()) {
    H5::Group g = file.createGroup("gains");
    for (const auto& [name, v] : gains->as_object()) {
      const double value = number_of(v);
      H5::DataSet d = g.createDataSet(std::string(name), H5::PredType::NATIVE_DOUBLE,
                                      H5::DataSpace(H5S_SCALAR));
      d.write(&value, H5::PredType::NATIVE_DOUBLE);
      std::string unit;
      for (const auto& [k, u] : info.gain_units) {
        if (k == name) unit = u;
      }
      string_attribute(d, "units", unit);
    }
  }
  if (const auto* timing = member(run, "timing"); timing != nullptr && timing->is_object()) {
    H5::Group g = file.createGroup("timing");
    const json::object& t = timing->as_object();
    for (const char* k : {"ticks", "overruns", "recorded_frames", "dropped_frames"}) {
      if (const auto* v = member(t, k); v != nullptr && v->is_number()) {
        uint_attribute(g, k, static_cast<std::uint64_t>(number_of(*v)));
      }
    }
    for (const char* stat : {"wakeup_latency_us", "compute_us"}) {
      const auto* s = member(t, stat);
      if (s == nullptr || !s->is_object()) continue;
      const std::string stem = std::string(stat).substr(0, std::string(stat).size() - 3);
      for (const char* p : {"p50", "p99", "p999", "max"}) {
        if (const auto* v = member(s->as_object(), p); v != nullptr && v->is_number()) {
          double_attribute(g, stem + "_" + p + "_us", number_of(*v));
        }
      }
    }
    // The bus's health over the run (API.md RigHealth), a group of its own: none without a bus.
    if (const auto* rh = member(t, "rig_health"); rh != nullptr && rh->is_object()) {
      H5::Group b = g.createGroup("rig_health");
      for (const auto& [k, v] : rh->as_object()) {
        const std::string key(k);
        if (v.is_string()) {
          string_attribute(b, key, std::string(v.as_string()));
        } else if (key == "bus_load" || key == "bitrate_bit_s") {
          double_attribute(b, key, number_of(v));
        } else if (v.is_number()) {
          uint_attribute(b, key, static_cast<std::uint64_t>(number_of(v)));
        }
      }
    }
  }
}

}  // namespace

std::string unit_in_brackets(const std::string& text) {
  const auto open = text.rfind('[');
  const auto close = text.rfind(']');
  if (open == std::string::npos || close == std::string::npos || close < open) return "";
  return text.substr(open + 1, close - open - 1);
}

std::string channel_unit(const std::string& channel, const std::string& reference_unit) {
  if (channel == "ref") return reference_unit;
  if (channel == "sim.in_contact") return "1";
  // Longest suffix first: "_rad_s2" before "_rad_s" before "_rad" and "_s".
  static const std::array<std::pair<const char*, const char*>, 8> suffixes = {{
      {"_Nms_rad", "N m s/rad"},
      {"_Nm_rad", "N m/rad"},
      {"_rad_s2", "rad/s^2"},
      {"_rad_s", "rad/s"},
      {"_Nm", "N m"},
      {"_rad", "rad"},
      {"_A", "A"},
      {"_s", "s"},
  }};
  for (const auto& [suffix, unit] : suffixes) {
    const std::string s(suffix);
    if (channel.size() > s.size() && channel.compare(channel.size() - s.size(), s.size(), s) == 0) {
      return unit;
    }
  }
  return "";
}

struct Hdf5SampleWriter::Impl {
  std::filesystem::path path;
  std::unique_lock<std::mutex> lock{export_mutex()};
  H5::H5File file;
  std::vector<std::string> channels;
  std::vector<H5::DataSet> sets;
  std::vector<std::vector<double>> pending;  // rows not yet written, up to one chunk
  std::uint64_t written = 0;                 // rows in the datasets
  bool finished = false;

  [[noreturn]] void fail(const H5::Exception& e) const {
    throw std::runtime_error(path.string() + ": HDF5: " + e.getFuncName() + ": " +
                             e.getDetailMsg());
  }

  void flush() {
    const std::size_t n = pending.empty() ? 0 : pending.front().size();
    if (n == 0) return;
    const hsize_t offset = written;
    const hsize_t count = n;
    const hsize_t size = written + n;
    for (std::size_t c = 0; c < sets.size(); ++c) {
      sets[c].extend(&size);
      H5::DataSpace space = sets[c].getSpace();
      space.selectHyperslab(H5S_SELECT_SET, &count, &offset);
      const H5::DataSpace memory(1, &count);
      sets[c].write(pending[c].data(), H5::PredType::NATIVE_DOUBLE, memory, space);
      pending[c].clear();
    }
    written = size;
  }
};

Hdf5SampleWriter::Hdf5SampleWriter(const std::filesystem::path& file,
                                   std::vector<std::string> channels, double period_s,
                                   std::uint64_t first_sample, std::size_t decimate,
                                   const Hdf5RunInfo& info)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = file;
  m.channels = std::move(channels);
  if (!(period_s > 0.0) || decimate == 0) {
    throw std::invalid_argument("HDF5 export: period_s and decimate must be positive");
  }
  try {
    H5::Exception::dontPrint();  // errors become exceptions, not text on stderr (per thread)
    m.file = H5::H5File(file.string(), H5F_ACC_TRUNC);
    write_metadata(m.file, info, m.channels, period_s, first_sample, decimate);
    const hsize_t zero = 0;
    const hsize_t unlimited = H5S_UNLIMITED;
    const hsize_t chunk = kChunkSamples;
    H5::DSetCreatPropList props;
    props.setChunk(1, &chunk);
    props.setShuffle();
    props.setDeflate(kDeflateLevel);
    const double nan = std::nan("");
    props.setFillValue(H5::PredType::NATIVE_DOUBLE, &nan);
    // No chunk cache: every chunk is written whole, once (flush()), so caching it would only
    // hold up to 1 MB per channel until the file closes.
    H5::DSetAccPropList access;
    access.setChunkCache(H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 0, H5D_CHUNK_CACHE_W0_DEFAULT);
    for (const auto& name : m.channels) {
      H5::DataSet d = m.file.createDataSet(name, H5::PredType::NATIVE_DOUBLE,
                                           H5::DataSpace(1, &zero, &unlimited), props, access);
      string_attribute(d, "units", channel_unit(name, info.reference_unit));
      m.sets.push_back(std::move(d));
    }
    m.pending.resize(m.channels.size());
    for (auto& p : m.pending) p.reserve(kChunkSamples);
  } catch (const H5::Exception& e) {
    std::error_code ignored;
    std::filesystem::remove(file, ignored);
    m.fail(e);
  }
}

Hdf5SampleWriter::~Hdf5SampleWriter() {
  if (impl_ && !impl_->finished) {
    try {
      impl_->sets.clear();
      impl_->file.close();
    } catch (const H5::Exception&) {  // the file is removed whatever its state
    }
    std::error_code ignored;
    std::filesystem::remove(impl_->path, ignored);
  }
}

void Hdf5SampleWriter::append(const std::vector<std::span<const double>>& columns) {
  Impl& m = *impl_;
  if (columns.size() != m.channels.size()) {
    throw std::invalid_argument("HDF5 export: " + std::to_string(columns.size()) + " columns for " +
                                std::to_string(m.channels.size()) + " channels");
  }
  const std::size_t n = columns.empty() ? 0 : columns.front().size();
  for (const auto& c : columns) {
    if (c.size() != n) throw std::invalid_argument("HDF5 export: columns of unequal length");
  }
  try {
    std::size_t done = 0;
    while (done < n) {
      const std::size_t room = kChunkSamples - (m.pending.empty() ? 0 : m.pending[0].size());
      const std::size_t take = std::min(room, n - done);
      for (std::size_t c = 0; c < columns.size(); ++c) {
        const auto part = columns[c].subspan(done, take);
        m.pending[c].insert(m.pending[c].end(), part.begin(), part.end());
      }
      done += take;
      if (!m.pending.empty() && m.pending[0].size() == kChunkSamples) m.flush();
    }
  } catch (const H5::Exception& e) {
    m.fail(e);
  }
}

void Hdf5SampleWriter::finish() {
  Impl& m = *impl_;
  try {
    m.flush();
    uint_attribute(m.file, "samples", m.written);
    m.sets.clear();
    m.file.close();
  } catch (const H5::Exception& e) {
    m.fail(e);
  }
  m.finished = true;
  m.lock.unlock();
}

std::uint64_t Hdf5SampleWriter::rows() const {
  const Impl& m = *impl_;
  return m.written + (m.pending.empty() ? 0 : m.pending[0].size());
}

std::vector<std::pair<std::string, std::string>> gain_units(
    const std::string& controller, const std::vector<std::pair<std::string, double>>& gains) {
  std::vector<std::pair<std::string, std::string>> units;
  for (const auto& [name, value] : gains) {
    std::string unit;
    try {
      unit = design_unit(controller, name);
    } catch (const std::logic_error&) {  // a gain without a documented unit: left blank
    }
    units.emplace_back(name, unit);
  }
  return units;
}

void write_result_hdf5(const std::filesystem::path& file, const json::value& plan_json,
                       const ExperimentPlan& plan, const RigProfile& profile,
                       const ExperimentResult& result, const json::object& document,
                       const std::string& software_version) {
  const Design design = design_controller(plan.controller, profile.plant);
  json::object gains;
  for (const auto& [k, v] : design.gains) gains[k] = v;
  Hdf5RunInfo info;
  json::object& e = info.experiment;
  e["type"] = std::string(to_string(plan.type));
  const LoopOutcome* trip = nullptr;
  for (const auto& r : result.runs) {
    if (trip == nullptr && r.outcome.end == LoopOutcome::End::tripped) trip = &r.outcome;
  }
  e["status"] = !result.failed ? "completed" : trip != nullptr ? "tripped" : "failed";
  e["plan"] = plan_json;
  e["run"] = {{"seed", sim_config_for(plan, profile).seed},
              {"software_version", software_version},
              {"gains", gains},
              {"profile", profile.name}};
  if (const auto* m = document.if_contains("metrics")) e["metrics"] = *m;
  e["trip"] = nullptr;
  if (trip != nullptr) {
    e["trip"] = {{"state", "tripped"},
                 {"reason", to_string(trip->trip.reason)},
                 {"tick", trip->trip.tick},
                 {"value", trip->trip.value},
                 {"detail", nullptr}};
  }
  for (const char* k : {"verdict", "expectations", "warnings"}) {
    if (const auto* v = document.if_contains(k)) e[k] = *v;
  }
  info.profile_snapshot = json_text(profile_json(profile));
  info.reference_unit = unit_in_brackets(design.reference);
  info.exported_by = software_version;
  info.gain_units = gain_units(design.controller, design.gains);

  if (result.runs.empty()) throw std::invalid_argument("HDF5 export: the experiment has no run");
  const Recording& first = result.runs.front().recording;
  Hdf5SampleWriter writer(file, first.names(), first.period_s(), 0, 1, info);
  std::vector<std::span<const double>> columns(first.names().size());
  for (const auto& r : result.runs) {
    for (std::size_t c = 0; c < columns.size(); ++c) columns[c] = r.recording.channel(c);
    writer.append(columns);
  }
  writer.finish();
}

}  // namespace jointrig
