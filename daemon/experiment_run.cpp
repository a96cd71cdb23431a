#include "daemon/experiment_run.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>

#include "rt_core/metrics.hpp"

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
                  ExperimentSignals{plan.reference, plan.disturbance_Nm, plan.excitation_A}, ticks);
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
    for (const auto& p : plan.points) {
      const PlantParams n = nominal_for_point(nominal, p);
      RunRecord run = run_one(plan, &p, n, executor, kept, next_sample, tag);
      next_sample += run.outcome.ticks;
      run.point = p;
      json::object o;
      const bool tripped = run.outcome.end == LoopOutcome::End::tripped;
      if (run.outcome.ticks == 0) {
        // A trip is latched: the points after a tripped one do not run.
        o = {{"stable", nullptr}};
      } else {
        try {
          o = step_metrics_json(plan, run, n, design);
        } catch (const std::invalid_argument& e) {
          o = {{"stable", false}, {"metrics_error", e.what()}};  // tripped before the step
        }
        if (tripped) o["stable"] = false;
      }
      if (tripped) {
        o["trip"] = {{"reason", to_string(run.outcome.trip.reason)},
                     {"tick", run.outcome.trip.tick},
                     {"value", number(run.outcome.trip.value)}};
      }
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
    m.emplace("points", std::move(points));
    m.emplace("all_stable", all_stable);
    return result;
  }
  RunRecord run = run_one(plan, nullptr, nominal, executor, kept, 0, tag);
  result.failed = run.outcome.end != LoopOutcome::End::completed;
  m.emplace("end", end_text(run.outcome));
  try {
    single_run_metrics(plan, run, nominal, design, sim, m);
  } catch (const std::invalid_argument& e) {
    // The record does not allow the metrics (a run stopped early): a failed experiment.
    m.emplace("metrics_error", e.what());
    result.failed = true;
  }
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
