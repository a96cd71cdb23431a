#include "rt_core/loop/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rt_core/core/check.hpp"

namespace jointrig {

const char* to_string(TripReason reason) noexcept {
  switch (reason) {
    case TripReason::none:
      return "none";
    case TripReason::estop:
      return "estop";
    case TripReason::watchdog:
      return "watchdog";
    case TripReason::rig_fault:
      return "rig_fault";
    case TripReason::rig_lost:
      return "rig_lost";
    case TripReason::sensor_invalid:
      return "sensor_invalid";
    case TripReason::current_limit:
      return "current_limit";
    case TripReason::torsion_torque_limit:
      return "torsion_torque_limit";
    case TripReason::load_velocity_limit:
      return "load_velocity_limit";
    case TripReason::load_angle_window:
      return "load_angle_window";
    case TripReason::disturbance_torque_limit:
      return "disturbance_torque_limit";
    case TripReason::instability:
      return "instability";
    case TripReason::command_invalid:
      return "command_invalid";
  }
  return "unknown";
}

SupervisorParams SupervisorParams::for_limits(const Limits& limits, double period_s) {
  SupervisorParams p;
  p.limits = limits;
  p.period_s = period_s;
  p.instability.period_s = period_s;
  p.instability.hysteresis = 0.02 * limits.torsion_torque_Nm;
  // A rig's defaults catch slow growth too: the conventional RRC LTC at K_e = 5.5 K_en (Table
  // 2.1, GM -5.5 dB) grows by only about 6.6 % per cycle near 63 Hz, and must trip before its
  // torsion torque reaches the limit. Eight half-cycles in a row that each grew keep a decaying
  // or merely sustained oscillation from tripping.
  p.instability.growth_ratio = 1.03;
  p.instability.growing_half_cycles = 8;
  return p;
}

void SupervisorParams::validate() const {
  require_positive("limits.current_A", limits.current_A);
  require_positive("limits.torsion_torque_Nm", limits.torsion_torque_Nm);
  require_positive("limits.load_velocity_rad_s", limits.load_velocity_rad_s);
  require_positive("limits.disturbance_torque_Nm", limits.disturbance_torque_Nm);
  require_finite("limits.load_angle_min_rad", limits.load_angle_min_rad);
  require_finite("limits.load_angle_max_rad", limits.load_angle_max_rad);
  if (limits.load_angle_min_rad >= limits.load_angle_max_rad) {
    throw std::invalid_argument(
        "limits.load_angle_min_rad must be below limits.load_angle_max_rad");
  }
  require_positive("supervisor.period_s", period_s);
  if (stale_ticks < 1) throw std::invalid_argument("supervisor.stale_ticks must be at least 1");
  require_non_negative("supervisor.watchdog_timeout_s", watchdog_timeout_s);
  require_non_negative("supervisor.ramp_time_s", ramp_time_s);
  if (instability.period_s != period_s) {
    throw std::invalid_argument("instability.period_s must equal supervisor.period_s");
  }
  instability.validate();
}

namespace {
SupervisorParams validated(const SupervisorParams& p) {
  p.validate();
  return p;
}
}  // namespace

Supervisor::Supervisor(const SupervisorParams& params, SafetySignals& signals)
    : params_(validated(params)), signals_(signals), oscillation_(params_.instability) {
  ramp_ticks_ = std::max<std::uint32_t>(
      1, static_cast<std::uint32_t>(std::ceil(params_.ramp_time_s / params_.period_s - 1e-9)));
  seen_resets_ = signals_.reset_requests.load(std::memory_order_acquire);
}

void Supervisor::reset() noexcept {
  trip_ = {};
  oscillation_.reset();
  have_frame_ = false;
  stale_count_ = 0;
  have_heartbeat_ = false;
  last_output_ = {};
  ramp_from_ = {};
  ramp_step_ = 0;
  signals_.trip_reason.store(TripReason::none, std::memory_order_release);
  signals_.trip_tick.store(0, std::memory_order_relaxed);
  signals_.trip_value.store(0.0, std::memory_order_relaxed);
}

void Supervisor::begin_run(bool instability_trip) noexcept {
  oscillation_.reset();
  oscillation_.set_enabled(instability_trip);
  params_.instability.enabled = instability_trip;
  have_frame_ = false;
  stale_count_ = 0;
  watchdog_armed_ = true;
  have_heartbeat_ = false;
}

void Supervisor::write_failed(RigStatus status) noexcept {
  trip(TripReason::rig_fault, static_cast<double>(status));
}

TripRecord SafetySignals::trip() const noexcept {
  TripRecord t;
  t.reason = trip_reason.load(std::memory_order_acquire);
  if (t.reason != TripReason::none) {
    t.tick = trip_tick.load(std::memory_order_relaxed);
    t.value = trip_value.load(std::memory_order_relaxed);
  }
  return t;
}

void Supervisor::trip(TripReason reason, double value) noexcept {
  if (tripped()) return;  // the first reason is the one kept
  trip_ = {reason, tick_, value};
  ramp_from_ = last_output_;
  ramp_step_ = 0;
  signals_.trip_tick.store(tick_, std::memory_order_relaxed);
  signals_.trip_value.store(value, std::memory_order_relaxed);
  signals_.trip_reason.store(reason, std::memory_order_release);
}

TripReason Supervisor::check_limits(const Sensors& s, double& value) const noexcept {
  const Limits& l = params_.limits;
  if (s.has(Channel::current) && std::abs(s.iq_A) > l.current_A) {
    value = s.iq_A;
    return TripReason::current_limit;
  }
  if (s.has(Channel::torsion_torque) && std::abs(s.tau_s_Nm) > l.torsion_torque_Nm) {
    value = s.tau_s_Nm;
    return TripReason::torsion_torque_limit;
  }
  if (s.has(Channel::load_velocity) && std::abs(s.omega_l_rad_s) > l.load_velocity_rad_s) {
    value = s.omega_l_rad_s;
    return TripReason::load_velocity_limit;
  }
  if (s.has(Channel::load_angle) &&
      (s.theta_l_rad < l.load_angle_min_rad || s.theta_l_rad > l.load_angle_max_rad)) {
    value = s.theta_l_rad;
    return TripReason::load_angle_window;
  }
  if (s.has(Channel::disturbance_torque) && std::abs(s.tau_d_Nm) > l.disturbance_torque_Nm) {
    value = s.tau_d_Nm;
    return TripReason::disturbance_torque_limit;
  }
  return TripReason::none;
}

namespace {
// A valid channel must hold a finite value.
bool valid_values_finite(const Sensors& s) noexcept {
  const struct {
    Channel c;
    double v;
  } channels[] = {{Channel::motor_angle, s.theta_m_rad},
                  {Channel::motor_velocity, s.omega_m_rad_s},
                  {Channel::current, s.iq_A},
                  {Channel::torsion_torque, s.tau_s_Nm},
                  {Channel::load_acceleration, s.a_l_rad_s2},
                  {Channel::load_angle, s.theta_l_rad},
                  {Channel::load_velocity, s.omega_l_rad_s},
                  {Channel::disturbance_torque, s.tau_d_Nm}};
  for (const auto& ch : channels) {
    if (s.has(ch.c) && !std::isfinite(ch.v)) return false;
  }
  return true;
}
}  // namespace

bool Supervisor::check(const Sensors& s, RigStatus read_status, std::int64_t now_ns,
                       std::uint64_t tick) noexcept {
  tick_ = tick;
  const std::uint32_t resets = signals_.reset_requests.load(std::memory_order_acquire);
  if (resets != seen_resets_) {
    seen_resets_ = resets;
    reset();
  }

  // Detectors with history advance every tick, tripped or not, so that a reset starts clean.
  const std::uint64_t beat = signals_.heartbeat.load(std::memory_order_acquire);
  if (!have_heartbeat_ || beat != last_heartbeat_) {
    have_heartbeat_ = true;
    last_heartbeat_ = beat;
    last_heartbeat_ns_ = now_ns;
  }
  const bool fresh =
      read_status != RigStatus::stale && (!have_frame_ || s.sequence != last_sequence_);
  stale_count_ = fresh ? 0 : stale_count_ + 1;
  have_frame_ = true;
  last_sequence_ = s.sequence;

  if (tripped()) return false;

  if (signals_.estop.load(std::memory_order_acquire)) {
    trip(TripReason::estop, 0.0);
  } else if (watchdog_armed_ && params_.watchdog_timeout_s > 0.0 &&
             static_cast<double>(now_ns - last_heartbeat_ns_) * 1e-9 > params_.watchdog_timeout_s) {
    trip(TripReason::watchdog, static_cast<double>(now_ns - last_heartbeat_ns_) * 1e-9);
  } else if (read_status == RigStatus::fault || read_status == RigStatus::not_active) {
    trip(TripReason::rig_fault, static_cast<double>(read_status));
  } else if (stale_count_ >= params_.stale_ticks) {
    trip(TripReason::rig_lost, static_cast<double>(stale_count_));
  } else if ((s.valid & params_.required_channels) != params_.required_channels ||
             !valid_values_finite(s)) {
    trip(TripReason::sensor_invalid, static_cast<double>(params_.required_channels & ~s.valid));
  } else {
    double value = 0.0;
    const TripReason limit = check_limits(s, value);
    if (limit != TripReason::none) {
      trip(limit, value);
    } else if (oscillation_.step(s.tau_s_Nm)) {
      trip(TripReason::instability, oscillation_.trip_peak());
    }
  }
  return !tripped();
}

Actuation Supervisor::limit(const Actuation& command) noexcept {
  if (!tripped()) {
    if (!std::isfinite(command.iq_ref_A) || !std::isfinite(command.tau_d_cmd_Nm)) {
      trip(TripReason::command_invalid, 0.0);
    } else {
      const Limits& l = params_.limits;
      last_output_ = {
          std::clamp(command.iq_ref_A, -l.current_A, l.current_A),
          std::clamp(command.tau_d_cmd_Nm, -l.disturbance_torque_Nm, l.disturbance_torque_Nm)};
      return last_output_;
    }
  }
  if (ramp_step_ < ramp_ticks_) ++ramp_step_;
  const double remaining =
      static_cast<double>(ramp_ticks_ - ramp_step_) / static_cast<double>(ramp_ticks_);
  last_output_ = {ramp_from_.iq_ref_A * remaining, ramp_from_.tau_d_cmd_Nm * remaining};
  return last_output_;
}

}  // namespace jointrig
