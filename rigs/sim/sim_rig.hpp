#pragma once
// The simulated rig: a nonlinear two-inertia joint with its drive, a disturbance actuator on the
// load side, an environment, and sensors like a real rig's. Implements rt_core/core/rig.hpp.
//
// Plant (sign conventions of rt_core/core/types.hpp; J_L = J_l + J_d, the load with the disturbance
// actuator's rotor rigidly coupled to it):
//   J_m omega_m' = K_t i_q - D_m omega_m - tau_c(omega_m) - tau_s / R_g                 (2.9)
//   tau_s        = K_s (theta_m / R_g - theta_l) + D_s (omega_m / R_g - omega_l)
//   J_L omega_l' = tau_s - tau_e + tau_d,  i.e. tau_l^ext = tau_e - tau_d               (2.65)
//   tau_c(w)     = F_c w / sqrt(w^2 + w_eps^2)   (Coulomb friction, smoothly regularised)
//   i_q'         = g_c (sat(i_q^ref) - i_q)      (current loop; i_q = sat(i_q^ref) if ideal)
//   tau_d'       = g_d (sat(tau_d^cmd) - tau_d)  (disturbance torque loop, or ideal)
//   tau_e        = K_e (theta_l - theta_c) + D_e omega_l           bilateral
//                = max(0, that) while theta_l > theta_c, else 0    unilateral (never pulls)
//                = 0                                               none
//
// Defects (SimConfig::Defects, all off by default): K_t, D_m, tau_c and K_s of the true plant
// scaled; a backlash dead zone of width b in the spring, tau_s = 0 while |twist| <= b/2, else
// K_s (twist - sign(twist) b/2) + D_s twist'; the torque sensor reading (1 + e) tau_s + offset.
//
// Sensors, sampled at the end of each period (the left limit at the next tick's start):
//   motor and load encoders: floor(theta / q) q with q = 2 pi / counts (or exact);
//   velocities: the drive's estimate, the backward difference of the encoder angle over one
//     period through a first-order low-pass y += (1 - exp(-g Ts)) (v - y) (or the exact
//     velocity when there is neither quantisation nor filter);
//   torsion torque and load acceleration through first-order lags g / (s + g), integrated with
//     the plant, plus Gaussian noise; current and disturbance torque plus Gaussian noise.
//
// Integration, `substeps` equal steps h per control period, the commands held over the period
// (zero-order hold):
//  - exponential (default): the plant is linear but for the Coulomb friction and the contact's
//    switching, so each step is x <- Ad x + Bd u with Ad, Bd the exact ZOH (matrix exponential)
//    of the linear dynamics of the present mode (free or in contact), the friction torque
//    evaluated at the velocity extrapolated to mid-step (1.5 w_k - 0.5 w_k-1) and held. Exact
//    for the linear rig whatever h; second order where the friction is smooth, first order
//    where it turns over or the contact switches. The backlash correction (the linear spring
//    torque minus the dead zone's) is held over the substep the same way, at its start.
//  - rk4: classical fourth-order Runge-Kutta on the full nonlinear equations (fourth order
//    where they are smooth; the same first order at friction reversals and contact switches).
// Everything is deterministic: the
// noise comes from the rig's own xoshiro256** (rigs/sim/rng.hpp) seeded by config.seed at
// activate(). write() advances the plant by one period; read() returns the sample taken at the end
// of the last write(); both are noexcept and allocation-free. With a command delay of N periods
// (config.command_delay_periods, the profile's [rig] delay_periods), the command that write()
// applies is the one written N writes before (zero for the first N): a fixed FIFO, so that the
// simulated rig is the same loop as a drive that applies its target at the next SYNC (N = 1).
// The measured current is the applied one.

#include <Eigen/Dense>
#include <array>
#include <string>

#include "rigs/sim/rng.hpp"
#include "rigs/sim/sim_config.hpp"
#include "rt_core/core/rig.hpp"
#include "rt_core/loop/recording.hpp"

namespace jointrig {

class SimRig final : public Rig, public ChannelSource {
 public:
  /// The plant's true state and a few derived signals, for tests and recording.
  struct Truth {
    double theta_m_rad = 0.0;
    double omega_m_rad_s = 0.0;
    double theta_l_rad = 0.0;
    double omega_l_rad_s = 0.0;
    double iq_A = 0.0;
    double tau_d_Nm = 0.0;
    double tau_s_Nm = 0.0;
    double tau_e_Nm = 0.0;  ///< environment torque tau_e (against positive load motion)
    double a_l_rad_s2 = 0.0;
    bool in_contact = false;
  };

  /// Throws std::invalid_argument naming the bad field.
  SimRig(const SimConfig& config, double period_s, std::string name = "sim");

  [[nodiscard]] std::string_view name() const override { return name_; }
  void configure() override {}
  void activate() override;
  void deactivate() noexcept override;
  RigStatus read(Sensors& out) noexcept override;
  RigStatus write(const Actuation& command) noexcept override;
  [[nodiscard]] double period_s() const override { return period_s_; }
  [[nodiscard]] bool can_run_fast() const override { return true; }
  [[nodiscard]] const ChannelSource* channels() const override { return this; }

  [[nodiscard]] std::span<const std::string_view> channel_names() const override;
  /// The names channel_names() gives, the same for every SimRig.
  static std::span<const std::string_view> truth_channel_names();
  void sample_channels(std::span<double> out) const noexcept override;

  [[nodiscard]] const Truth& truth() const { return truth_; }
  /// The configuration as run (SimConfig::effective()), with the plant's defects (friction and
  /// stiffness scale, K_t error) folded into plant, coulomb_Nm and Ds_Nms_rad and reset in
  /// defects; the backlash and the sensor's offset and gain error stay in defects.
  [[nodiscard]] const SimConfig& config() const { return c_; }

 private:
  static constexpr int kStates = 8;
  using State = std::array<double, kStates>;
  enum : int { kThm, kWm, kThl, kWl, kIq, kTd, kTrq, kAcc };

  using Vector = Eigen::Matrix<double, kStates, 1>;
  // The exact ZOH of one substep in one mode: x <- Ad x + Bd u, u = [i_q, tau_d, -tau_c, 1].
  struct StepMatrices {
    Eigen::Matrix<double, kStates, kStates> ad;
    Eigen::Matrix<double, kStates, 4> bd;
    // The ZOH input column of the backlash correction c = tau_s^linear - tau_s (subtracted from
    // the spring torque), held over the substep like the friction; zero without backlash.
    Vector backlash = Vector::Zero();
  };

  void derivative(const State& x, State& dx) const noexcept;
  void rk4(double h) noexcept;
  // One substep; held[mode] = Bd u over the inputs held for the period (all but the friction).
  void exponential_step(const Vector (&held)[2]) noexcept;
  void build_exponential(double h);
  void take_sample() noexcept;
  [[nodiscard]] double environment_torque(double theta_l, double omega_l) const noexcept;
  // tau_s of a twist theta_m / R_g - theta_l and its rate, with the backlash's dead zone.
  [[nodiscard]] double spring_torque(double twist, double twist_rate) const noexcept;

  SimConfig c_;
  double period_s_;
  std::string name_;
  // Derived constants (the derivative is evaluated 4 x substeps times a tick: no divisions).
  double inv_jm_ = 0.0;
  double inv_jl_ = 0.0;
  double inv_rg_ = 0.0;
  double eps2_ = 0.0;           // coulomb_velocity^2
  double backlash_half_ = 0.0;  // half the dead zone's width [rad]; 0: no backlash
  StepMatrices step_[2];        // exact ZOH over one substep, [0] free, [1] in contact
  double inv_q_motor_ = 0.0;
  double inv_q_load_ = 0.0;
  double inv_period_ = 0.0;
  double q_motor_ = 0.0;  // encoder quantum [rad]; 0: exact
  double q_load_ = 0.0;
  double velocity_alpha_ = 1.0;
  bool estimate_velocity_ = false;
  bool estimate_load_velocity_ = false;

  // Run state.
  bool active_ = false;
  bool fault_ = false;
  State x_{};
  double omega_m_prev_ = 0.0;  // motor velocity one substep ago (friction extrapolation)
  double iq_cmd_ = 0.0;        // saturated commands held over the period
  double td_cmd_ = 0.0;
  // The command delay (config.command_delay_periods = N): the commands of the last N writes,
  // the oldest at pending_head_, preallocated.
  std::array<Actuation, kMaxSimDelayPeriods> pending_{};
  int pending_head_ = 0;
  double theta_m_meas_prev_ = 0.0;
  double theta_l_meas_prev_ = 0.0;
  double omega_m_est_ = 0.0;
  double omega_l_est_ = 0.0;
  std::uint64_t sequence_ = 0;
  Rng rng_;
  Sensors sample_;
  Truth truth_;
};

}  // namespace jointrig
