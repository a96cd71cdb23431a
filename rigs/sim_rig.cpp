#include "rigs/sim_rig.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace jointrig {

namespace {

constexpr std::array<std::string_view, 7> kTruthChannels = {
    "sim.theta_l_rad", "sim.omega_l_rad_s", "sim.tau_s_Nm",  "sim.tau_e_Nm",
    "sim.iq_A",        "sim.tau_d_Nm",      "sim.in_contact"};

double saturate(double v, double limit) noexcept {
  if (limit <= 0.0) return v;
  return v > limit ? limit : (v < -limit ? -limit : v);
}

double quantise(double v, double q) noexcept {
  return q > 0.0 ? std::floor(v / q) * q : v;
}

}  // namespace

SimRig::SimRig(const SimConfig& config, double period_s, std::string name)
    : c_(config.effective()), period_s_(period_s), name_(std::move(name)) {
  config.validate();
  if (!std::isfinite(period_s) || period_s <= 0.0) {
    throw std::invalid_argument("sim.period_s must be positive and finite");
  }
  inv_jm_ = 1.0 / c_.plant.Jm_kgm2;
  inv_jl_ = 1.0 / c_.load_inertia_kgm2();
  const double turn = 2.0 * std::numbers::pi;
  q_motor_ =
      c_.sensors.encoder_counts > 0 ? turn / static_cast<double>(c_.sensors.encoder_counts) : 0.0;
  q_load_ = c_.sensors.load_encoder_counts > 0
                ? turn / static_cast<double>(c_.sensors.load_encoder_counts)
                : 0.0;
  const double g = c_.sensors.velocity_filter_rad_s;
  velocity_alpha_ = g > 0.0 ? 1.0 - std::exp(-g * period_s_) : 1.0;
  estimate_velocity_ = q_motor_ > 0.0 || g > 0.0;
  estimate_load_velocity_ = q_load_ > 0.0 || g > 0.0;
  activate();
  active_ = false;
}

void SimRig::activate() {
  x_.fill(0.0);
  iq_cmd_ = 0.0;
  td_cmd_ = 0.0;
  theta_m_meas_prev_ = 0.0;
  theta_l_meas_prev_ = 0.0;
  omega_m_est_ = 0.0;
  omega_l_est_ = 0.0;
  sequence_ = 0;
  fault_ = false;
  rng_.reseed(c_.seed);
  take_sample();
  active_ = true;
}

void SimRig::deactivate() noexcept {
  active_ = false;
  iq_cmd_ = 0.0;
  td_cmd_ = 0.0;
}

double SimRig::environment_torque(double theta_l, double omega_l) const noexcept {
  const auto& e = c_.environment;
  const double d = theta_l - e.theta_c_rad;
  switch (e.mode) {
    case EnvironmentMode::none:
      return 0.0;
    case EnvironmentMode::bilateral:
      return e.Ke_Nm_rad * d + e.De_Nms_rad * omega_l;
    case EnvironmentMode::unilateral: {
      if (d <= 0.0) return 0.0;
      const double f = e.Ke_Nm_rad * d + e.De_Nms_rad * omega_l;
      return f > 0.0 ? f : 0.0;
    }
  }
  return 0.0;
}

void SimRig::derivative(const State& x, State& dx) const noexcept {
  const auto& p = c_.plant;
  const double iq = c_.current_bandwidth_rad_s > 0.0 ? x[kIq] : iq_cmd_;
  const double td = c_.disturbance.bandwidth_rad_s > 0.0 ? x[kTd] : td_cmd_;
  const double tau_s =
      p.Ks_Nm_rad * (x[kThm] / p.Rg - x[kThl]) + c_.Ds_Nms_rad * (x[kWm] / p.Rg - x[kWl]);
  double friction = p.Dm_Nms_rad * x[kWm];
  if (c_.coulomb_Nm > 0.0) {
    const double w = x[kWm];
    friction += c_.coulomb_Nm * w /
                std::sqrt(w * w + c_.coulomb_velocity_rad_s * c_.coulomb_velocity_rad_s);
  }
  const double a_m = (p.Kt_Nm_A * iq - friction - tau_s / p.Rg) * inv_jm_;          // (2.9)
  const double a_l = (tau_s - environment_torque(x[kThl], x[kWl]) + td) * inv_jl_;  // (2.65)
  dx[kThm] = x[kWm];
  dx[kWm] = a_m;
  dx[kThl] = x[kWl];
  dx[kWl] = a_l;
  dx[kIq] = c_.current_bandwidth_rad_s * (iq_cmd_ - x[kIq]);
  dx[kTd] = c_.disturbance.bandwidth_rad_s * (td_cmd_ - x[kTd]);
  dx[kTrq] = c_.sensors.torque_bandwidth_rad_s * (tau_s - x[kTrq]);
  dx[kAcc] = c_.sensors.accelerometer_bandwidth_rad_s * (a_l - x[kAcc]);
}

void SimRig::rk4(double h) noexcept {
  State k1;
  State k2;
  State k3;
  State k4;
  State y;
  derivative(x_, k1);
  for (int i = 0; i < kStates; ++i) y[i] = x_[i] + 0.5 * h * k1[i];
  derivative(y, k2);
  for (int i = 0; i < kStates; ++i) y[i] = x_[i] + 0.5 * h * k2[i];
  derivative(y, k3);
  for (int i = 0; i < kStates; ++i) y[i] = x_[i] + h * k3[i];
  derivative(y, k4);
  for (int i = 0; i < kStates; ++i) x_[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

RigStatus SimRig::write(const Actuation& command) noexcept {
  if (!active_) return RigStatus::not_active;
  if (fault_) return RigStatus::fault;
  if (!std::isfinite(command.iq_ref_A) || !std::isfinite(command.tau_d_cmd_Nm)) {
    return RigStatus::fault;
  }
  iq_cmd_ = saturate(command.iq_ref_A, c_.max_current_A);
  td_cmd_ = saturate(command.tau_d_cmd_Nm, c_.disturbance.max_torque_Nm);
  const double h = period_s_ / c_.substeps;
  for (int i = 0; i < c_.substeps; ++i) rk4(h);
  for (const double v : x_) {
    if (!std::isfinite(v)) fault_ = true;
  }
  take_sample();
  return fault_ ? RigStatus::fault : RigStatus::ok;
}

RigStatus SimRig::read(Sensors& out) noexcept {
  if (!active_) return RigStatus::not_active;
  out = sample_;
  return fault_ ? RigStatus::fault : RigStatus::ok;
}

void SimRig::take_sample() noexcept {
  State dx;
  derivative(x_, dx);
  const auto& p = c_.plant;
  Truth& t = truth_;
  t.theta_m_rad = x_[kThm];
  t.omega_m_rad_s = x_[kWm];
  t.theta_l_rad = x_[kThl];
  t.omega_l_rad_s = x_[kWl];
  t.iq_A = c_.current_bandwidth_rad_s > 0.0 ? x_[kIq] : iq_cmd_;
  t.tau_d_Nm = c_.disturbance.bandwidth_rad_s > 0.0 ? x_[kTd] : td_cmd_;
  t.tau_s_Nm =
      p.Ks_Nm_rad * (x_[kThm] / p.Rg - x_[kThl]) + c_.Ds_Nms_rad * (x_[kWm] / p.Rg - x_[kWl]);
  t.tau_e_Nm = environment_torque(x_[kThl], x_[kWl]);
  t.a_l_rad_s2 = dx[kWl];
  t.in_contact =
      c_.environment.mode == EnvironmentMode::bilateral ||
      (c_.environment.mode == EnvironmentMode::unilateral && x_[kThl] > c_.environment.theta_c_rad);

  const auto& s = c_.sensors;
  Sensors& m = sample_;
  m.theta_m_rad = quantise(t.theta_m_rad, q_motor_);
  m.theta_l_rad = quantise(t.theta_l_rad, q_load_);
  if (estimate_velocity_) {
    const double v = sequence_ == 0 ? 0.0 : (m.theta_m_rad - theta_m_meas_prev_) / period_s_;
    omega_m_est_ += velocity_alpha_ * (v - omega_m_est_);
    m.omega_m_rad_s = omega_m_est_;
  } else {
    m.omega_m_rad_s = t.omega_m_rad_s;
  }
  if (estimate_load_velocity_) {
    const double v = sequence_ == 0 ? 0.0 : (m.theta_l_rad - theta_l_meas_prev_) / period_s_;
    omega_l_est_ += velocity_alpha_ * (v - omega_l_est_);
    m.omega_l_rad_s = omega_l_est_;
  } else {
    m.omega_l_rad_s = t.omega_l_rad_s;
  }
  theta_m_meas_prev_ = m.theta_m_rad;
  theta_l_meas_prev_ = m.theta_l_rad;
  auto noise = [this](double sigma) { return sigma > 0.0 ? sigma * rng_.gaussian() : 0.0; };
  m.iq_A = t.iq_A + noise(s.current_noise_A);
  m.tau_s_Nm = (s.torque_bandwidth_rad_s > 0.0 ? x_[kTrq] : t.tau_s_Nm) + noise(s.torque_noise_Nm);
  m.a_l_rad_s2 = (s.accelerometer_bandwidth_rad_s > 0.0 ? x_[kAcc] : t.a_l_rad_s2) +
                 noise(s.accelerometer_noise_rad_s2);
  m.tau_d_Nm = t.tau_d_Nm + noise(s.disturbance_torque_noise_Nm);
  m.valid = static_cast<std::uint32_t>(Channel::motor_angle) |
            static_cast<std::uint32_t>(Channel::motor_velocity) |
            static_cast<std::uint32_t>(Channel::current) |
            static_cast<std::uint32_t>(Channel::torsion_torque) |
            static_cast<std::uint32_t>(Channel::load_acceleration) |
            static_cast<std::uint32_t>(Channel::load_angle) |
            static_cast<std::uint32_t>(Channel::load_velocity) |
            static_cast<std::uint32_t>(Channel::disturbance_torque);
  m.sequence = ++sequence_;
}

std::span<const std::string_view> SimRig::channel_names() const {
  return kTruthChannels;
}

void SimRig::sample_channels(std::span<double> out) const noexcept {
  const Truth& t = truth_;
  const double v[kTruthChannels.size()] = {
      t.theta_l_rad, t.omega_l_rad_s,         t.tau_s_Nm, t.tau_e_Nm, t.iq_A,
      t.tau_d_Nm,    t.in_contact ? 1.0 : 0.0};
  for (std::size_t i = 0; i < out.size() && i < kTruthChannels.size(); ++i) out[i] = v[i];
}

}  // namespace jointrig
