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

LoopOutcome run_ticks(Rig& rig, ExperimentTick& tick, Recording& rec, std::uint64_t ticks,
                      const ChannelSource* extra, Supervisor* supervisor) noexcept {
  LoopOutcome out;
  Sensors s;
  TickSample sample;
  const double ts = tick.period_s();
  for (std::uint64_t k = 0; k < ticks; ++k) {
    const RigStatus status = rig.read(s);
    // A stale frame is the supervisor's to judge (rig_lost after a few); a fault ends the run.
    bool run = status == RigStatus::ok || status == RigStatus::stale;
    if (supervisor != nullptr) {
      const auto now_ns =
          static_cast<std::int64_t>(std::llround(static_cast<double>(k) * ts * 1e9));
      run = supervisor->check(s, status, now_ns, k);
    }
    Actuation a = run ? tick.compute(s, k, sample) : Actuation{};
    if (!run) {
      sample.tick = k;
      sample.t_s = static_cast<double>(k) * ts;
      sample.sensors = s;
    }
    if (supervisor != nullptr) a = supervisor->limit(a);
    sample.command = a;
    (void)record_tick(rec, sample, extra);
    out.ticks = k + 1;
    const RigStatus written = rig.write(a);
    if (supervisor != nullptr && supervisor->tripped()) {
      out.end = LoopOutcome::End::tripped;
      out.trip = supervisor->trip();
      return out;
    }
    if (status == RigStatus::fault || status == RigStatus::not_active ||
        written == RigStatus::fault || written == RigStatus::not_active) {
      out.end = LoopOutcome::End::rig_fault;
      return out;
    }
  }
  return out;
}

}  // namespace jointrig
