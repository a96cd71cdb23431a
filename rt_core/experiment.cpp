#include "rt_core/experiment.hpp"

#include <algorithm>
#include <cmath>

namespace jointrig {

Actuation ExperimentTick::compute(const Sensors& s, std::uint64_t tick,
                                  TickSample& sample) noexcept {
  const double t = static_cast<double>(tick) * controller_.period_s();
  const double ref = signals_.reference(t);
  const double excitation = signals_.current_excitation_A(t);
  Actuation a;
  a.iq_ref_A = controller_.step(s, ref) + excitation;
  a.tau_d_cmd_Nm = signals_.disturbance_Nm(t);
  sample.tick = tick;
  sample.t_s = t;
  sample.reference = ref;
  sample.excitation_A = excitation;
  sample.sensors = s;
  sample.command = a;
  return a;
}

std::vector<std::string> recording_channels(const ChannelSource* extra) {
  std::vector<std::string> names(kTickChannels.begin(), kTickChannels.end());
  if (extra != nullptr) {
    for (const auto n : extra->channel_names()) names.emplace_back(n);
  }
  return names;
}

bool record_tick(Recording& rec, const TickSample& x, const ChannelSource* extra) noexcept {
  const std::span<double> row = rec.next_row();
  const Sensors& s = x.sensors;
  const double values[kTickChannels.size()] = {
      x.t_s,         x.reference,     x.excitation_A, x.command.iq_ref_A, x.command.tau_d_cmd_Nm,
      s.theta_m_rad, s.omega_m_rad_s, s.iq_A,         s.tau_s_Nm,         s.a_l_rad_s2,
      s.theta_l_rad, s.omega_l_rad_s, s.tau_d_Nm};
  if (row.size() < kTickChannels.size()) return false;
  std::copy(std::begin(values), std::end(values), row.begin());
  if (extra != nullptr) extra->sample_channels(row.subspan(kTickChannels.size()));
  return rec.commit_row();
}

RunOutcome run_ticks(Rig& rig, ExperimentTick& tick, Recording& rec, std::uint64_t ticks,
                     const ChannelSource* extra, const Limits* limits) noexcept {
  RunOutcome out;
  Sensors s;
  TickSample sample;
  for (std::uint64_t k = 0; k < ticks; ++k) {
    if (rig.read(s) != RigStatus::ok) {
      out.end = RunOutcome::End::rig_fault;
      out.reason = "rig read failed";
      return out;
    }
    Actuation a = tick.compute(s, k, sample);
    if (limits != nullptr) {
      a.iq_ref_A = std::clamp(a.iq_ref_A, -limits->current_A, limits->current_A);
      a.tau_d_cmd_Nm =
          std::clamp(a.tau_d_cmd_Nm, -limits->disturbance_torque_Nm, limits->disturbance_torque_Nm);
      sample.command = a;
    }
    (void)record_tick(rec, sample, extra);
    out.ticks = k + 1;
    if (limits != nullptr) {
      if (!(std::abs(s.tau_s_Nm) <= limits->torsion_torque_Nm)) {
        out.end = RunOutcome::End::limit;
        out.reason = "torsion torque limit";
        return out;
      }
      if (!(std::abs(s.omega_l_rad_s) <= limits->load_velocity_rad_s)) {
        out.end = RunOutcome::End::limit;
        out.reason = "load velocity limit";
        return out;
      }
      if (!(s.theta_l_rad >= limits->load_angle_min_rad &&
            s.theta_l_rad <= limits->load_angle_max_rad)) {
        out.end = RunOutcome::End::limit;
        out.reason = "load angle window";
        return out;
      }
    }
    if (rig.write(a) != RigStatus::ok) {
      out.end = RunOutcome::End::rig_fault;
      out.reason = "rig write failed";
      return out;
    }
  }
  return out;
}

}  // namespace jointrig
