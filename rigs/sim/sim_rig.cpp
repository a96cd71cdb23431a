#include "rigs/sim/sim_rig.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "rt_core/linear/state_space.hpp"

namespace jointrig {

namespace {

constexpr std::array<std::string_view, 7> kTruthChannels = {
    "sim.theta_l_rad", "sim.omega_l_rad_s", "sim.tau_s_Nm",  "sim.tau_e_Nm",
    "sim.iq_A",        "sim.tau_d_Nm",      "sim.in_contact"};

double saturate(double v, double limit) noexcept {
  if (limit <= 0.0) return v;
  return v > limit ? limit : (v < -limit ? -limit : v);
}

// floor(v / q) q, with 1/q precomputed (the tick avoids divisions).
double quantise(double v, double q, double inv_q) noexcept {
  return q > 0.0 ? std::floor(v * inv_q) * q : v;
}

// Osborne's balancing of M = [[A, B], [0, 0]]: powers of two d such that row and column norms
// of diag(d) M diag(d)^-1 are alike (the similarity is exact in floating point).
Eigen::VectorXd balancing(const Eigen::MatrixXd& ab) {
  const auto n = ab.rows();
  const auto m = ab.cols();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(m, m);
  aug.topRows(n) = ab;
  Eigen::VectorXd d = Eigen::VectorXd::Ones(m);
  for (int sweep = 0; sweep < 32; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < m; ++i) {
      const double r = aug.row(i).cwiseAbs().sum() - std::abs(aug(i, i));
      const double c = aug.col(i).cwiseAbs().sum() - std::abs(aug(i, i));
      if (r == 0.0 || c == 0.0) continue;
      const double f = std::exp2(std::round(0.5 * std::log2(c / r)));
      if (f == 1.0) continue;
      aug.row(i) *= f;
      aug.col(i) /= f;
      d(i) *= f;
      changed = true;
    }
    if (!changed) break;
  }
  return d;
}

}  // namespace

SimRig::SimRig(const SimConfig& config, double period_s, std::string name)
    : c_(config.effective()), period_s_(period_s), name_(std::move(name)) {
  config.validate();
  // The plant's defects, folded into the plant that runs (x 1.0 is exact: no defect, no change).
  auto& d = c_.defects;
  c_.plant.Kt_Nm_A *= 1.0 + d.kt_error;
  c_.plant.Dm_Nms_rad *= d.friction_scale;
  c_.coulomb_Nm *= d.friction_scale;
  c_.plant.Ks_Nm_rad *= d.stiffness_scale;
  d.kt_error = 0.0;
  d.friction_scale = 1.0;
  d.stiffness_scale = 1.0;
  backlash_half_ = 0.5 * d.backlash_rad;
  if (!std::isfinite(period_s) || period_s <= 0.0) {
    throw std::invalid_argument("sim.period_s must be positive and finite");
  }
  inv_jm_ = 1.0 / c_.plant.Jm_kgm2;
  inv_jl_ = 1.0 / c_.load_inertia_kgm2();
  inv_rg_ = 1.0 / c_.plant.Rg;
  eps2_ = c_.coulomb_velocity_rad_s * c_.coulomb_velocity_rad_s;
  const double turn = 2.0 * std::numbers::pi;
  q_motor_ =
      c_.sensors.encoder_counts > 0 ? turn / static_cast<double>(c_.sensors.encoder_counts) : 0.0;
  q_load_ = c_.sensors.load_encoder_counts > 0
                ? turn / static_cast<double>(c_.sensors.load_encoder_counts)
                : 0.0;
  inv_q_motor_ = q_motor_ > 0.0 ? 1.0 / q_motor_ : 0.0;
  inv_q_load_ = q_load_ > 0.0 ? 1.0 / q_load_ : 0.0;
  inv_period_ = 1.0 / period_s_;
  const double g = c_.sensors.velocity_filter_rad_s;
  velocity_alpha_ = g > 0.0 ? 1.0 - std::exp(-g * period_s_) : 1.0;
  estimate_velocity_ = q_motor_ > 0.0 || g > 0.0;
  estimate_load_velocity_ = q_load_ > 0.0 || g > 0.0;
  build_exponential(period_s_ / c_.substeps);
  activate();
  active_ = false;
}

void SimRig::activate() {
  x_.fill(0.0);
  omega_m_prev_ = 0.0;
  iq_cmd_ = 0.0;
  td_cmd_ = 0.0;
  pending_.fill(Actuation{});
  pending_head_ = 0;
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

double SimRig::spring_torque(double twist, double twist_rate) const noexcept {
  if (backlash_half_ > 0.0) {
    if (twist > backlash_half_) {
      twist -= backlash_half_;
    } else if (twist < -backlash_half_) {
      twist += backlash_half_;
    } else {
      return 0.0;  // inside the dead zone the teeth do not touch
    }
  }
  return c_.plant.Ks_Nm_rad * twist + c_.Ds_Nms_rad * twist_rate;
}

void SimRig::derivative(const State& x, State& dx) const noexcept {
  const auto& p = c_.plant;
  const double iq = c_.current_bandwidth_rad_s > 0.0 ? x[kIq] : iq_cmd_;
  const double td = c_.disturbance.bandwidth_rad_s > 0.0 ? x[kTd] : td_cmd_;
  const double tau_s = spring_torque(x[kThm] * inv_rg_ - x[kThl], x[kWm] * inv_rg_ - x[kWl]);
  const double w = x[kWm];
  double friction = p.Dm_Nms_rad * w;
  if (c_.coulomb_Nm > 0.0) friction += c_.coulomb_Nm * w / std::sqrt(w * w + eps2_);
  const double a_m = (p.Kt_Nm_A * iq - friction - tau_s * inv_rg_) * inv_jm_;       // (2.9)
  const double a_l = (tau_s - environment_torque(x[kThl], x[kWl]) + td) * inv_jl_;  // (2.65)
  dx[kThm] = w;
  dx[kWm] = a_m;
  dx[kThl] = x[kWl];
  dx[kWl] = a_l;
  dx[kIq] = c_.current_bandwidth_rad_s * (iq_cmd_ - x[kIq]);
  dx[kTd] = c_.disturbance.bandwidth_rad_s * (td_cmd_ - x[kTd]);
  dx[kTrq] = c_.sensors.torque_bandwidth_rad_s * (tau_s - x[kTrq]);
  dx[kAcc] = c_.sensors.accelerometer_bandwidth_rad_s * (a_l - x[kAcc]);
}

// The linear dynamics of SimRig's equations (see the header), free and in contact, as
// x' = A x + B u with u = [i_q^ref, tau_d^cmd, -tau_c, 1], discretised exactly by ZOH over h.
void SimRig::build_exponential(double h) {
  const auto& p = c_.plant;
  const auto& e = c_.environment;
  const int nu = 4;
  for (int contact = 0; contact < 2; ++contact) {
    // A fifth input, the backlash correction, is discretised apart (below): the four others'
    // matrices are the same whether the rig has backlash or not.
    using Row = Eigen::Matrix<double, 1, kStates + 5>;
    auto unit = [](int i) {
      Row r = Row::Zero();
      r(i) = 1.0;
      return r;
    };
    const int u_iq = kStates;
    const int u_td = kStates + 1;
    const int u_fric = kStates + 2;
    const int u_one = kStates + 3;
    const Row iq = c_.current_bandwidth_rad_s > 0.0 ? unit(kIq) : unit(u_iq);
    const Row td = c_.disturbance.bandwidth_rad_s > 0.0 ? unit(kTd) : unit(u_td);
    const Row tau_s = p.Ks_Nm_rad * (unit(kThm) / p.Rg - unit(kThl)) +
                      c_.Ds_Nms_rad * (unit(kWm) / p.Rg - unit(kWl));
    Row tau_e = Row::Zero();
    if (contact == 1) {
      tau_e = e.Ke_Nm_rad * unit(kThl) + e.De_Nms_rad * unit(kWl) -
              e.Ke_Nm_rad * e.theta_c_rad * unit(u_one);
    }
    const Row a_m =
        (p.Kt_Nm_A * iq - p.Dm_Nms_rad * unit(kWm) - tau_s / p.Rg + unit(u_fric)) * inv_jm_;
    const Row a_l = (tau_s - tau_e + td) * inv_jl_;
    Eigen::Matrix<double, kStates, kStates + 5> ab5 =
        Eigen::Matrix<double, kStates, kStates + 5>::Zero();
    ab5.row(kThm) = unit(kWm);
    ab5.row(kWm) = a_m;
    ab5.row(kThl) = unit(kWl);
    ab5.row(kWl) = a_l;
    ab5.row(kIq) = c_.current_bandwidth_rad_s * (unit(u_iq) - unit(kIq));
    ab5.row(kTd) = c_.disturbance.bandwidth_rad_s * (unit(u_td) - unit(kTd));
    ab5.row(kTrq) = c_.sensors.torque_bandwidth_rad_s * (tau_s - unit(kTrq));
    ab5.row(kAcc) = c_.sensors.accelerometer_bandwidth_rad_s * (a_l - unit(kAcc));
    if (backlash_half_ > 0.0) {
      // tau_s = tau_s^linear - c: c enters the motor as +c / R_g, the load and the sensor as -c.
      const int u_bl = kStates + 4;
      ab5(kWm, u_bl) = inv_jm_ / p.Rg;
      ab5(kWl, u_bl) = -inv_jl_;
      ab5(kTrq, u_bl) = -c_.sensors.torque_bandwidth_rad_s;
      ab5(kAcc, u_bl) = -c_.sensors.accelerometer_bandwidth_rad_s * inv_jl_;
      const Eigen::MatrixXd full = ab5;
      const Eigen::VectorXd d5 = balancing(full);
      const Eigen::MatrixXd dx5 = d5.head(kStates).asDiagonal();
      const Eigen::MatrixXd dx5_inv = d5.head(kStates).cwiseInverse().asDiagonal();
      const Eigen::MatrixXd du5_inv = d5.tail(nu + 1).cwiseInverse().asDiagonal();
      const StateSpace cont5(dx5 * full.leftCols(kStates) * dx5_inv,
                             dx5 * full.rightCols(nu + 1) * du5_inv,
                             Eigen::MatrixXd::Zero(0, kStates), Eigen::MatrixXd::Zero(0, nu + 1));
      const StateSpace z5 = discretize_zoh(cont5, h);
      step_[contact].backlash = dx5_inv * z5.B.col(nu) * d5(kStates + nu);
    }
    const Eigen::Matrix<double, kStates, kStates + 4> ab = ab5.leftCols(kStates + 4);
    // The sensor rows make [A B] badly scaled (g_acc K_s / J_l ~ 5e8 against 1): balanced by a
    // diagonal similarity first, else the matrix exponential's scaling and squaring loses
    // digits in every entry.
    const Eigen::VectorXd d = balancing(ab);
    const Eigen::MatrixXd dx = d.head(kStates).asDiagonal();
    const Eigen::MatrixXd dx_inv = d.head(kStates).cwiseInverse().asDiagonal();
    const Eigen::MatrixXd du_inv = d.tail(nu).cwiseInverse().asDiagonal();
    const StateSpace cont(dx * ab.leftCols(kStates) * dx_inv, dx * ab.rightCols(nu) * du_inv,
                          Eigen::MatrixXd::Zero(0, kStates), Eigen::MatrixXd::Zero(0, nu));
    const StateSpace z = discretize_zoh(cont, h);
    const Eigen::MatrixXd du = d.tail(nu).asDiagonal();
    step_[contact].ad = dx_inv * z.A * dx;
    step_[contact].bd = dx_inv * z.B * du;
  }
}

void SimRig::exponential_step(const Vector (&held)[2]) noexcept {
  const auto& e = c_.environment;
  bool contact = e.mode == EnvironmentMode::bilateral;
  if (e.mode == EnvironmentMode::unilateral) {
    const double d = x_[kThl] - e.theta_c_rad;
    contact = d > 0.0 && e.Ke_Nm_rad * d + e.De_Nms_rad * x_[kWl] > 0.0;
  }
  double coulomb = 0.0;
  if (c_.coulomb_Nm > 0.0) {
    // Held at the velocity extrapolated to mid-step from the last two (second order where the
    // friction is smooth, like Adams-Bashforth 2).
    const double w = 1.5 * x_[kWm] - 0.5 * omega_m_prev_;
    coulomb = c_.coulomb_Nm * w / std::sqrt(w * w + eps2_);
  }
  omega_m_prev_ = x_[kWm];
  const StepMatrices& m = step_[contact ? 1 : 0];
  Eigen::Map<Vector> x(x_.data());
  Vector next = held[contact ? 1 : 0] - coulomb * m.bd.col(2);
  if (backlash_half_ > 0.0) {
    // The correction c = tau_s^linear - tau_s at the substep's start, held.
    const double twist = x_[kThm] * inv_rg_ - x_[kThl];
    const double rate = x_[kWm] * inv_rg_ - x_[kWl];
    const double linear = c_.plant.Ks_Nm_rad * twist + c_.Ds_Nms_rad * rate;
    next += (linear - spring_torque(twist, rate)) * m.backlash;
  }
  next.noalias() += m.ad.lazyProduct(x);  // unrolled (Eigen would call its general gemv)
  x = next;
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
  Actuation applied = command;
  if (c_.command_delay_periods > 0) {
    auto& slot = pending_[static_cast<std::size_t>(pending_head_)];
    applied = slot;
    slot = command;
    pending_head_ = pending_head_ + 1 == c_.command_delay_periods ? 0 : pending_head_ + 1;
  }
  iq_cmd_ = saturate(applied.iq_ref_A, c_.max_current_A);
  td_cmd_ = saturate(applied.tau_d_cmd_Nm, c_.disturbance.max_torque_Nm);
  if (c_.integrator == SimIntegrator::exponential) {
    // The inputs but the friction are held over the period: their Bd u once, not per substep.
    Vector held[2];
    for (int mode = 0; mode < 2; ++mode) {
      const auto& bd = step_[mode].bd;
      held[mode] = bd.col(0) * iq_cmd_ + bd.col(1) * td_cmd_ + bd.col(3);
    }
    for (int i = 0; i < c_.substeps; ++i) exponential_step(held);
  } else {
    const double h = period_s_ / c_.substeps;
    for (int i = 0; i < c_.substeps; ++i) rk4(h);
  }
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
  Truth& t = truth_;
  t.theta_m_rad = x_[kThm];
  t.omega_m_rad_s = x_[kWm];
  t.theta_l_rad = x_[kThl];
  t.omega_l_rad_s = x_[kWl];
  t.iq_A = c_.current_bandwidth_rad_s > 0.0 ? x_[kIq] : iq_cmd_;
  t.tau_d_Nm = c_.disturbance.bandwidth_rad_s > 0.0 ? x_[kTd] : td_cmd_;
  t.tau_s_Nm = spring_torque(x_[kThm] * inv_rg_ - x_[kThl], x_[kWm] * inv_rg_ - x_[kWl]);
  t.tau_e_Nm = environment_torque(x_[kThl], x_[kWl]);
  t.a_l_rad_s2 = (t.tau_s_Nm - t.tau_e_Nm + t.tau_d_Nm) * inv_jl_;  // (2.65)
  t.in_contact =
      c_.environment.mode == EnvironmentMode::bilateral ||
      (c_.environment.mode == EnvironmentMode::unilateral && x_[kThl] > c_.environment.theta_c_rad);

  const auto& s = c_.sensors;
  Sensors& m = sample_;
  m.theta_m_rad = quantise(t.theta_m_rad, q_motor_, inv_q_motor_);
  m.theta_l_rad = quantise(t.theta_l_rad, q_load_, inv_q_load_);
  if (estimate_velocity_) {
    const double v = sequence_ == 0 ? 0.0 : (m.theta_m_rad - theta_m_meas_prev_) * inv_period_;
    omega_m_est_ += velocity_alpha_ * (v - omega_m_est_);
    m.omega_m_rad_s = omega_m_est_;
  } else {
    m.omega_m_rad_s = t.omega_m_rad_s;
  }
  if (estimate_load_velocity_) {
    const double v = sequence_ == 0 ? 0.0 : (m.theta_l_rad - theta_l_meas_prev_) * inv_period_;
    omega_l_est_ += velocity_alpha_ * (v - omega_l_est_);
    m.omega_l_rad_s = omega_l_est_;
  } else {
    m.omega_l_rad_s = t.omega_l_rad_s;
  }
  theta_m_meas_prev_ = m.theta_m_rad;
  theta_l_meas_prev_ = m.theta_l_rad;
  auto noise = [this](double sigma) { return sigma > 0.0 ? sigma * rng_.gaussian() : 0.0; };
  m.iq_A = t.iq_A + noise(s.current_noise_A);
  double torque = s.torque_bandwidth_rad_s > 0.0 ? x_[kTrq] : t.tau_s_Nm;
  const auto& d = c_.defects;
  if (d.torque_gain_error != 0.0 || d.torque_offset_Nm != 0.0) {
    torque = (1.0 + d.torque_gain_error) * torque + d.torque_offset_Nm;
  }
  m.tau_s_Nm = torque + noise(s.torque_noise_Nm);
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

std::span<const std::string_view> SimRig::truth_channel_names() {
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
