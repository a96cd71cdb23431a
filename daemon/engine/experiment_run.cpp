#include "daemon/engine/experiment_run.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include "rt_core/experiment/metrics.hpp"

namespace jointrig {

namespace json = boost::json;

namespace {

// NaN and infinities are not JSON: they become null.
json::value number(double v) {
  return std::isfinite(v) ? json::value(v) : json::value(nullptr);
}

std::string end_text(const LoopOutcome& o) {
  switch (o.end) {
    case LoopOutcome::End::completed:
      return "completed";
    case LoopOutcome::End::tripped:
      return std::string("tripped: ") + to_string(o.trip.reason);
    case LoopOutcome::End::rig_fault:
      return "rig fault";
    case LoopOutcome::End::aborted:
      return "aborted";
  }
  return "completed";
}

RunRecord run_one(const ExperimentPlan& plan, const KeSweepPoint* point, const PlantParams& nominal,
                  RunExecutor& executor, const std::vector<std::string>& kept,
                  std::uint64_t first_sample, std::int64_t tag) {
  const Rig& rig = executor.rig();
  const double ts = rig.period_s();
  const auto ticks = static_cast<std::uint64_t>(std::llround(plan.duration_s / ts));
  PreparedRun run(std::make_unique<Controller>(make_controller(plan.controller, nominal, ts)),
                  ExperimentSignals{plan.reference.tabulated(ts), plan.disturbance_Nm.tabulated(ts),
                                    plan.excitation_A.tabulated(ts)},
                  ticks);
  run.first_sample = first_sample;
  run.tag = tag;
  run.instability_trip = plan.instability_trip;
  try {
    run.rig_state = rig.prepare_run(run_settings(plan, point));
  } catch (const std::invalid_argument& e) {
    rethrow_field_error(e);
  }
  RunRecord r{{}, Recording(recording_channels(rig.channels()), ticks, ts, kept), {}};
  run.recording = &r.recording;
  executor.execute(run);
  r.outcome = run.outcome;
  return r;
}

// A scalar metric by name: in the metrics object, or in its "identification" (frf).
std::optional<double> metric_value(const json::object& m, const std::string& name) {
  const json::value* v = m.if_contains(name);
  if (v == nullptr) {
    if (const auto* id = m.if_contains("identification"); id != nullptr && id->is_object()) {
      v = id->as_object().if_contains(name);
    }
  }
  if (v == nullptr || !(v->is_number())) return std::nullopt;
  return v->to_number<double>();
}

// Evaluates the plan's expectations on `m`; failures become reasons (prefixed by `where`).
void hold_expectations(const ExperimentPlan& plan, const json::object& m,
                       std::optional<std::size_t> point, const std::string& where,
                       ExperimentResult& result) {
  for (const auto& e : plan.expect) {
    const ExpectResult r = evaluate(e.metric, e.limits, metric_value(m, e.metric));
    if (!r.passed()) result.reasons.push_back(where + "expect." + e.metric + ": " + r.reason);
    result.expectations.push_back(to_json(r, point));
  }
}

std::string unstable_text(const json::object& m) {
  std::string s = "unstable";
  if (const auto g = metric_value(m, "growth_rate_1_s")) {
    char buf[64];
    std::snprintf(buf, sizeof buf, " (growth rate %.3g 1/s)", *g);
    s += buf;
  }
  return s;
}

json::object step_json(const StepMetrics& m) {
  return {{"rise_time_s", number(m.rise_time_s)},
          {"overshoot_pct", number(m.overshoot_pct)},
          {"settling_time_s", number(m.settling_time_s)},
          {"final_value", number(m.final_value)},
          {"steady_state_error", number(m.steady_state_error)},
          {"peak_torsion_torque_Nm", number(m.peak_torsion_torque_Nm)},
          {"growth_rate_1_s", number(m.oscillation.growth_rate_1_s)},
          {"oscillation_frequency_rad_s", number(m.oscillation.frequency_rad_s)},
          {"stable", m.stable}};
}

json::object step_metrics_json(const ExperimentPlan& plan, const RunRecord& run,
                               const PlantParams& nominal, const Design& design) {
  const std::string output = step_output_channel(plan, design);
  const auto y = channel_values(run.recording, output, nominal);
  const double fs = 1.0 / run.recording.period_s();
  StepSpec spec;
  spec.start_s = plan.reference.start_s();
  spec.target = plan.reference(plan.duration_s);
  // y0: where the reference was before the step (the output's rest value when it tracks).
  spec.initial = plan.reference(spec.start_s - run.recording.period_s());
  spec.band = plan.step_band;
  spec.analysis_delay_s = plan.step_analysis_delay_s;
  spec.smoothing_s = plan.step_smoothing_s;
  const bool completed = run.outcome.end == LoopOutcome::End::completed;
  const StepMetrics m = step_metrics(y, run.recording.channel("tau_s_Nm"), fs, spec, completed);
  json::object o = step_json(m);
  o.emplace("output", output);
  o.emplace("target", number(spec.target));
  o.emplace("initial", number(spec.initial));
  return o;
}

json::object frf_json(const FrfMetrics& m, const FrfSpec& spec) {
  json::object o{{"input", spec.input == FrfInput::current ? "current" : "disturbance"},
                 {"response", spec.input == FrfInput::current ? "a_m / tau_m [1/(kg m^2)]"
                                                              : "a_l / tau_d [1/(kg m^2)]"},
                 {"mean_coherence", number(m.mean_coherence)},
                 {"identified", m.identified}};
  if (m.identified) {
    o.emplace("identification", json::object{{"omega_a_rad_s", number(m.id.omega_a_rad_s)},
                                             {"omega_r_rad_s", number(m.id.omega_r_rad_s)},
                                             {"Jm_kgm2", number(m.id.Jm_kgm2)},
                                             {"Jl_kgm2", number(m.id.Jl_kgm2)},
                                             {"Ks_Nm_rad", number(m.id.Ks_Nm_rad)},
                                             {"zeta_zero", number(m.id.fit.zeta_z)},
                                             {"zeta_pole", number(m.id.fit.zeta_p)}});
  } else {
    o.emplace("identification_error", m.identification_error);
  }
  // The estimate over the fit band, as arrays.
  json::array f;
  json::array mag;
  json::array phase;
  json::array coh;
  for (std::size_t i = 0; i < m.response.h.size(); ++i) {
    const double hz = m.response.frequency_hz[i];
    if (hz < spec.f_min_hz || hz > spec.f_max_hz) continue;
    f.push_back(number(hz));
    mag.push_back(number(20.0 * std::log10(std::abs(m.response.h[i]))));
    phase.push_back(number(std::arg(m.response.h[i]) * 180.0 / std::numbers::pi));
    coh.push_back(number(m.response.coherence[i]));
  }
  o.emplace("frequency_hz", std::move(f));
  o.emplace("magnitude_db", std::move(mag));
  o.emplace("phase_deg", std::move(phase));
  o.emplace("coherence", std::move(coh));
  return o;
}

void single_run_metrics(const ExperimentPlan& plan, const RunRecord& run,
                        const PlantParams& nominal, const Design& design, const SimConfig& sim,
                        json::object& m);

}  // namespace

json::object trip_json(const TripRecord& t) {
  return {{"reason", to_string(t.reason)}, {"tick", t.tick}, {"value", number(t.value)}};
}

std::string trip_text(const TripRecord& t) {
  char buf[96];
  std::snprintf(buf, sizeof buf, " at tick %llu (value %.6g)",
                static_cast<unsigned long long>(t.tick), t.value);
  return std::string("tripped: ") + std::string(to_string(t.reason)) + buf;
}

OfflineExecutor::OfflineExecutor(const RigProfile& profile, const RigOptions& options)
    : rig_(make_rig(profile, options)) {
  SupervisorParams sp = SupervisorParams::for_limits(profile.limits, rig_->period_s());
  sp.watchdog_timeout_s = 0.0;
  supervisor_ = std::make_unique<Supervisor>(sp, signals_);
  rig_->configure();
  rig_->activate();
  loop_ = std::make_unique<RtLoop>(*rig_, *supervisor_, nullptr, rig_->can_run_fast());
}

OfflineExecutor::~OfflineExecutor() {
  rig_->deactivate();
}

void OfflineExecutor::execute(PreparedRun& run) {
  // As on a rig, a trip stays latched for the rest of the experiment: the runs after it (later
  // ke_sweep points) end at once.
  (void)run_offline(*loop_, run);
}

ExperimentResult run_experiment(const ExperimentPlan& plan, const RigProfile& profile) {
  OfflineExecutor executor(profile);
  return run_experiment(plan, profile, executor);
}

std::vector<RigSetting> run_settings(const ExperimentPlan& plan, const KeSweepPoint* point) {
  std::vector<RigSetting> settings = plan.rig;
  if (point != nullptr) {
    RigSetting ke;
    ke.key = "environment.Ke_Nm_rad";
    ke.number = point->Ke_Nm_rad;
    settings.push_back(ke);
  }
  return settings;
}

std::vector<std::string> metric_channels(const ExperimentPlan& plan, const Design& design) {
  // What single_run_metrics() and step_metrics_json() read; channel_values() derives the
  // external torque and the impulses from tau_s and a_l.
  std::vector<std::string> names = {"tau_s_Nm", "a_l_rad_s2",  "tau_d_Nm",
                                    "iq_A",     "theta_m_rad", "theta_l_rad"};
  if (plan.type == ExperimentType::step || plan.type == ExperimentType::ke_sweep) {
    const std::string output = step_output_channel(plan, design);
    const auto recorded = recording_channels(nullptr);  // the tick's own channels
    if (std::find(names.begin(), names.end(), output) == names.end() &&
        std::find(recorded.begin(), recorded.end(), output) != recorded.end()) {
      names.push_back(output);
    }
  }
  return names;
}

ExperimentResult run_experiment(const ExperimentPlan& plan, const RigProfile& profile,
                                RunExecutor& executor, KeptChannels kept_channels,
                                std::int64_t tag) {
  ExperimentResult result;
  const SimConfig sim = sim_config_for(plan, profile);
  std::uint64_t next_sample = 0;
  const PlantParams& nominal = profile.plant;
  const Design design = design_controller(plan.controller, nominal);
  const std::vector<std::string> kept = kept_channels == KeptChannels::metrics
                                            ? metric_channels(plan, design)
                                            : std::vector<std::string>{};
  json::object& m = result.metrics;
  if (plan.type == ExperimentType::ke_sweep) {
    json::array points;
    bool all_stable = true;
    std::size_t not_run = 0;
    for (std::size_t i = 0; i < plan.points.size(); ++i) {
      const KeSweepPoint& p = plan.points[i];
      const PlantParams n = nominal_for_point(nominal, p);
      RunRecord run = run_one(plan, &p, n, executor, kept, next_sample, tag);
      next_sample += run.outcome.ticks;
      run.point = p;
      char where_buf[64];
      // Text numbers points from 1, as the page and the CLI do; the API's `point` is the index i.
      std::snprintf(where_buf, sizeof where_buf, "point %zu (K_e/K_en %.4g): ", i + 1,
                    p.Ke_Nm_rad / p.Ken_Nm_rad);
      const std::string where = where_buf;
      json::object o;
      const bool tripped = run.outcome.end == LoopOutcome::End::tripped;
      if (run.outcome.ticks == 0) {
        // A trip is latched: the points after a tripped one do not run.
        o = {{"stable", nullptr}};
        ++not_run;
        if (!tripped) result.reasons.push_back(where + "not run: " + end_text(run.outcome));
      } else {
        try {
          o = step_metrics_json(plan, run, n, design);
        } catch (const std::invalid_argument& e) {
          o = {{"stable", false}, {"metrics_error", e.what()}};  // tripped before the step
        }
        if (tripped) {
          o["stable"] = false;
          if (!result.trip) result.trip = run.outcome.trip;
          result.reasons.push_back(where + trip_text(run.outcome.trip));
        } else if (run.outcome.end != LoopOutcome::End::completed) {
          result.reasons.push_back(where + end_text(run.outcome));
        } else if (const auto* err = o.if_contains("metrics_error")) {
          result.reasons.push_back(where + "metrics: " + std::string(err->as_string()));
        } else if (!(o.at("stable").is_bool() && o.at("stable").as_bool())) {
          result.reasons.push_back(where + unstable_text(o));
        }
        hold_expectations(plan, o, i, where, result);
      }
      if (tripped) o["trip"] = trip_json(run.outcome.trip);
      o.emplace("Ke_Nm_rad", p.Ke_Nm_rad);
      o.emplace("Ken_Nm_rad", p.Ken_Nm_rad);
      o.emplace("ratio", p.Ke_Nm_rad / p.Ken_Nm_rad);
      o.emplace("end", run.outcome.ticks == 0 && tripped
                           ? "not run: the rig tripped at an earlier point"
                           : end_text(run.outcome));
      all_stable = all_stable && o.at("stable").is_bool() && o.at("stable").as_bool();
      points.push_back(std::move(o));
      result.runs.push_back(std::move(run));
    }
    if (result.trip && not_run > 0) {
      result.reasons.push_back(std::to_string(not_run) +
                               " later point(s) not run: the trip stays latched until a reset");
    }
    m.emplace("points", std::move(points));
    m.emplace("all_stable", all_stable);
    result.failed = !result.reasons.empty();
    return result;
  }
  RunRecord run = run_one(plan, nullptr, nominal, executor, kept, 0, tag);
  m.emplace("end", end_text(run.outcome));
  if (run.outcome.end == LoopOutcome::End::tripped) {
    result.trip = run.outcome.trip;
    m.emplace("trip", trip_json(run.outcome.trip));
    result.reasons.push_back(trip_text(run.outcome.trip));
  } else if (run.outcome.end != LoopOutcome::End::completed) {
    result.reasons.push_back(end_text(run.outcome));
  }
  try {
    single_run_metrics(plan, run, nominal, design, sim, m);
    // A step that did not settle into a decaying response fails, as an unstable ke_sweep point.
    if (plan.type == ExperimentType::step && result.reasons.empty()) {
      if (const auto* st = m.if_contains("stable");
          st != nullptr && st->is_bool() && !st->as_bool()) {
        result.reasons.push_back(unstable_text(m));
      }
    }
  } catch (const std::invalid_argument& e) {
    // The record does not allow the metrics (a run stopped early): a failed experiment.
    m.emplace("metrics_error", e.what());
    result.reasons.push_back(std::string("metrics: ") + e.what());
  }
  hold_expectations(plan, m, std::nullopt, "", result);
  result.failed = !result.reasons.empty();
  result.runs.push_back(std::move(run));
  return result;
}

namespace {

void single_run_metrics(const ExperimentPlan& plan, const RunRecord& run,
                        const PlantParams& nominal, const Design& design, const SimConfig& sim,
                        json::object& m) {
  const Recording& rec = run.recording;
  const double fs = 1.0 / rec.period_s();
  switch (plan.type) {
    case ExperimentType::step: {
      json::object o = step_metrics_json(plan, run, nominal, design);
      for (auto& [k, v] : o) m.emplace(k, v);
      break;
    }
    case ExperimentType::backdrive: {
      BackdriveSpec spec = plan.backdrive;
      spec.Jl_nominal_kgm2 = nominal.Jl_kgm2;
      spec.excitation_start_s = plan.disturbance_Nm.start_s();
      spec.excitation_end_s = std::min(plan.disturbance_Nm.end_s(), plan.duration_s);
      const auto b = backdrive_metrics(rec.channel("a_l_rad_s2"), rec.channel("tau_d_Nm"),
                                       rec.channel("tau_s_Nm"), fs, spec);
      m.emplace("gbf_low_db", number(b.gbf_low_db));
      m.emplace("gbf_low_kgm2_inv", number(b.gbf_low_kgm2_inv));
      m.emplace("gbf_ideal_kgm2_inv", number(1.0 / nominal.Jl_kgm2));
      m.emplace("resonance_peak_db", number(b.resonance_peak_db));
      m.emplace("resonance_frequency_rad_s", number(b.resonance_frequency_rad_s));
      m.emplace("residual_rms_rad_s2", number(b.residual_rms_rad_s2));
      m.emplace("noise_rms_rad_s2", number(b.noise_rms_rad_s2));
      m.emplace("residual_vibration_rms_rad_s2", number(b.residual_vibration_rms_rad_s2));
      m.emplace("residual_frequency_rad_s", number(b.residual_frequency_rad_s));
      m.emplace("impact_torque_Nm", number(b.impact_torque_Nm));
      m.emplace("omega_a_nominal_rad_s", number(nominal.omega_a()));
      break;
    }
    case ExperimentType::frf: {
      FrfSpec spec = plan.frf;
      spec.nominal = nominal;
      const bool current = spec.input == FrfInput::current;
      const auto f = frf_metrics(rec.channel(current ? "iq_A" : "tau_d_Nm"),
                                 rec.channel(current ? "theta_m_rad" : "a_l_rad_s2"), fs, spec);
      for (auto& [k, v] : frf_json(f, spec)) m.emplace(k, v);
      break;
    }
    case ExperimentType::contact: {
      ContactSpec spec = plan.contact;
      spec.theta_c_rad = sim.environment.theta_c_rad;
      spec.Jl_nominal_kgm2 = nominal.Jl_kgm2;
      const auto c = contact_metrics(rec.channel("theta_l_rad"), rec.channel("tau_s_Nm"),
                                     rec.channel("a_l_rad_s2"), fs, spec);
      m.emplace("contacts", c.contacts);
      m.emplace("bounces", c.bounces);
      m.emplace("first_contact_s", number(c.first_contact_s));
      m.emplace("approach_velocity_rad_s", number(c.approach_velocity_rad_s));
      m.emplace("impact_torque_Nm", number(c.impact_torque_Nm));
      m.emplace("impact_external_torque_Nm", number(c.impact_external_torque_Nm));
      m.emplace("time_to_rest_s", number(c.time_to_rest_s));
      m.emplace("final_velocity_rad_s", number(c.final_velocity_rad_s));
      m.emplace("at_rest", c.at_rest);
      m.emplace("rebound_velocity_rad_s", number(c.rebound_velocity_rad_s));
      m.emplace("restitution", number(c.restitution));
      m.emplace("final_distance_rad", number(c.final_distance_rad));
      break;
    }
    case ExperimentType::ke_sweep:
      break;
  }
}

}  // namespace

json::object result_document(const ExperimentPlan& plan, const RigProfile& profile,
                             const ExperimentResult& result) {
  json::array runs;
  for (const auto& r : result.runs) {
    runs.push_back({{"end", end_text(r.outcome)},
                    {"ticks", r.outcome.ticks},
                    {"samples", r.recording.rows()}});
  }
  json::array reasons;
  for (const auto& r : result.reasons) reasons.emplace_back(r);
  json::array channels;
  if (!result.runs.empty()) {
    for (const auto& n : result.runs.front().recording.names()) channels.emplace_back(n);
  }
  return {{"type", to_string(plan.type)},
          {"name", plan.name},
          {"controller", plan.controller.type},
          {"profile", profile.name},
          {"period_s", profile.period_s},
          {"duration_s", plan.duration_s},
          {"failed", result.failed},
          {"verdict", {{"passed", !result.failed}, {"reasons", std::move(reasons)}}},
          {"expectations", result.expectations},
          {"trip", result.trip ? json::value(trip_json(*result.trip)) : json::value(nullptr)},
          {"warnings", json::array()},
          {"runs", std::move(runs)},
          {"channels", std::move(channels)},
          {"metrics", result.metrics}};
}

void write_samples_csv(const std::filesystem::path& file, const ExperimentPlan& plan,
                       const RigProfile& profile, const ExperimentResult& result) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  const bool sweep = plan.type == ExperimentType::ke_sweep;
  std::vector<std::string> names = plan.channels;
  if (names.empty() && !result.runs.empty()) names = result.runs.front().recording.names();
  if (sweep) out << "point,";
  for (std::size_t i = 0; i < names.size(); ++i) out << (i == 0 ? "" : ",") << names[i];
  out << "\n";
  char buf[32];
  for (std::size_t p = 0; p < result.runs.size(); ++p) {
    const auto& run = result.runs[p];
    const PlantParams nominal = sweep ? nominal_for_point(profile.plant, run.point) : profile.plant;
    std::vector<std::vector<double>> cols;
    cols.reserve(names.size());
    for (const auto& n : names) cols.push_back(channel_values(run.recording, n, nominal));
    for (std::size_t k = 0; k < run.recording.rows(); k += plan.decimation) {
      if (sweep) out << p << ",";
      for (std::size_t i = 0; i < cols.size(); ++i) {
        // Shortest round-trip form: the file holds the samples bit for bit.
        const auto r = std::to_chars(buf, buf + sizeof buf, cols[i][k]);
        if (i > 0) out << ",";
        out.write(buf, r.ptr - buf);
      }
      out << "\n";
    }
  }
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

}  // namespace jointrig
