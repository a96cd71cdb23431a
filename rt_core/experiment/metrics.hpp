#pragma once
// Metrics of the experiment types (Sections 3.3, 4.5, 5.3), computed after a run from the
// recorded channels (never in the tick). They use measured channels only, so that they mean the
// same on a simulated and on a real rig. Quantities that cannot be determined are NaN.
//
//  step      the response y of the controlled quantity to a reference step of amplitude A at t0
//            from y0 towards y_target: rise time 10 -> 90 %, overshoot, 2 % settling time,
//            steady-state error, peak |tau_s|, and the dominant oscillation of y - y_target
//            after the step (growth rate sigma of its envelope, frequency); unstable when it grows.
//  backdrive the disturbance actuator applies tau_d: G_bf = a_l / tau_l^ext with tau_l^ext = -tau_d
//            (rt_core/core/types.hpp), so an ideally back-drivable joint has |G_bf| = 1/J_ln (2.8):
//            its low-frequency level relative to 1/J_ln in dB, the largest resonance peak, the
//            residual vibration of a_l in a window after the excitation (RMS less the noise
//            floor measured at rest before it, and the dominant frequency) and the impact torque
//            max |tau_s|.
//  frf       H1 estimate with coherence, and identification of omega_a, omega_r, J_m, J_l, K_s
//            from a fit of the two-inertia response (see identify()).
//  contact   contacts with the environment at theta_c (theta_l beyond it, with hysteresis),
//            bounces, impact torque, time to rest and final load velocity.

#include <span>
#include <string>
#include <vector>

#include "rt_core/core/plant_params.hpp"
#include "rt_core/experiment/frf.hpp"
#include "rt_core/loop/recording.hpp"

namespace jointrig {

/// Channels derived from the recorded ones (not recorded in the tick):
///   "tau_ext_est_Nm"  = tau_s - J_ln a_l, the external torque of (2.65) from the sensors;
///   "impulse_s_Nms"   = int tau_s dt, the torsion force impulse P_s of Chapter 5;
///   "impulse_ext_Nms" = int tau_ext_est dt, the external force impulse P_e.
/// Any recorded channel name returns that channel. Throws std::invalid_argument otherwise.
std::vector<double> channel_values(const Recording& rec, const std::string& name,
                                   const PlantParams& nominal);

/// The dominant oscillation of a deviation signal e over e[from, end).
struct Oscillation {
  double growth_rate_1_s = 0.0;  ///< sigma of the envelope exp(sigma t) (> 0: growing)
  double frequency_rad_s = 0.0;  ///< peak of the spectrum
  double rms_first = 0.0;        ///< RMS (about the mean) of the first eighth of the window
  double rms_last = 0.0;         ///< and of the last eighth
};
Oscillation oscillation(std::span<const double> e, double sample_rate_hz, std::size_t from);

struct StepSpec {
  double start_s = 0.0;            ///< t0, when the reference steps
  double initial = 0.0;            ///< y0, the output before the step
  double target = 0.0;             ///< y_target, where it should settle
  double band = 0.02;              ///< settling band, fraction of |target - initial|
  double analysis_delay_s = 0.05;  ///< the oscillation is analysed from t0 + this
  /// Rise, overshoot and settling are read from y through a centred moving average this long,
  /// so that sensor noise does not count as overshoot or keep y out of the band; 0: raw. It
  /// flattens fast peaks slightly: by (w T)^2 / 24 of an oscillation at w, T this length.
  double smoothing_s = 0.002;
};
struct StepMetrics {
  double rise_time_s = 0.0;
  double overshoot_pct = 0.0;
  double settling_time_s = 0.0;     ///< from t0; NaN if it never settles
  double final_value = 0.0;         ///< mean over the last 10 %
  double steady_state_error = 0.0;  ///< target - final value
  double peak_torsion_torque_Nm = 0.0;
  Oscillation oscillation;
  bool stable = true;
};
/// `completed`: the run reached its end (not stopped by a limit or a rig fault).
StepMetrics step_metrics(std::span<const double> y, std::span<const double> tau_s,
                         double sample_rate_hz, const StepSpec& spec, bool completed);

struct BackdriveSpec {
  double Jl_nominal_kgm2 = 0.0;  ///< J_ln of the ideal G_bf
  double low_min_hz = 0.5;       ///< low-frequency band of the G_bf level
  double low_max_hz = 2.0;
  double max_hz = 200.0;            ///< resonance search up to here
  double excitation_start_s = 0.0;  ///< the sensor noise floor is measured before this
  double excitation_end_s = 0.0;    ///< residual vibration is measured from here + delay
  double residual_delay_s = 0.0;
  double residual_window_s = 0.25;  ///< for this long; 0: to the end of the record
};
struct BackdriveMetrics {
  double gbf_low_db = 0.0;        ///< mean of 20 log10(|G_bf| J_ln) over the low band (0 dB: ideal)
  double gbf_low_kgm2_inv = 0.0;  ///< mean |G_bf| there [1/(kg m^2)]
  double resonance_peak_db = 0.0;  ///< max of 20 log10(|G_bf| J_ln) above the low band
  double resonance_frequency_rad_s = 0.0;
  double residual_rms_rad_s2 = 0.0;  ///< RMS of a_l (about its mean) in the residual window
  double noise_rms_rad_s2 = 0.0;     ///< RMS of a_l before the excitation (at rest); NaN if none
  /// sqrt(residual^2 - noise^2): the vibration without the sensor's noise floor.
  double residual_vibration_rms_rad_s2 = 0.0;
  double residual_frequency_rad_s = 0.0;
  double impact_torque_Nm = 0.0;
  FrequencyResponse gbf;  ///< the estimate G_bf(f) used
};
BackdriveMetrics backdrive_metrics(std::span<const double> a_l, std::span<const double> tau_d,
                                   std::span<const double> tau_s, double sample_rate_hz,
                                   const BackdriveSpec& spec);

enum class FrfInput : std::uint8_t {
  current,      ///< i_q -> theta_m: a_m / tau_m = (1/J_m)(s^2 + omega_a^2)/(s^2 + omega_r^2)
  disturbance,  ///< tau_d -> a_l: a_l / tau_d = (1/J_l)(s^2 + omega_m0^2)/(s^2 + omega_r^2)
};
struct FrfSpec {
  FrfInput input = FrfInput::current;
  double start_s = 0.0;    ///< records are used from here (after the start transient)
  double f_min_hz = 10.0;  ///< fit band
  double f_max_hz = 200.0;
  std::size_t segment = 8192;
  SpectralWindow window = SpectralWindow::hann;
  double min_coherence = 0.8;
  PlantParams nominal;  ///< K_tn and R_g are taken from here
  /// How the records are cut (rt_core/experiment/frf.hpp's rule, shared with the API's measured
  /// response).
  [[nodiscard]] H1Spec h1() const { return {start_s, segment, window}; }
};
/// Two-inertia parameters from a fitted response (omega_m0^2 = K_s / (J_m R_g^2)):
///   current:     J_m = 1/K, omega_a = omega_z, omega_r = omega_p,
///                J_l = R_g^2 J_m (omega_r^2/omega_a^2 - 1), K_s = J_l omega_a^2;
///   disturbance: J_l = 1/K, omega_r = omega_p, omega_a^2 = omega_p^2 - omega_z^2,
///                K_s = J_l omega_a^2, J_m = K_s / (omega_z^2 R_g^2).
/// J_l is the whole load side, the disturbance actuator's rotor included.
struct FrfIdentification {
  double omega_a_rad_s = 0.0;
  double omega_r_rad_s = 0.0;
  double Jm_kgm2 = 0.0;
  double Jl_kgm2 = 0.0;
  double Ks_Nm_rad = 0.0;
  ResonanceFit fit;
};
FrfIdentification identify(const ResonanceFit& fit, FrfInput input, double Rg);

struct FrfMetrics {
  FrequencyResponse response;   ///< a_m / tau_m or a_l / tau_d, in SI
  double mean_coherence = 0.0;  ///< over the fit band
  bool identified = false;
  std::string identification_error;  ///< why not, if not
  FrfIdentification id;
};
/// x: i_q [A] or tau_d [N m]; y: theta_m [rad] or a_l [rad/s^2].
FrfMetrics frf_metrics(std::span<const double> x, std::span<const double> y, double sample_rate_hz,
                       const FrfSpec& spec);

struct ContactSpec {
  double theta_c_rad = 0.0;      ///< where the environment begins (contact for theta_l > it)
  double hysteresis_rad = 2e-5;  ///< a contact ends only below theta_c - this
  double rest_velocity_rad_s = 0.01;
  double Jl_nominal_kgm2 = 0.0;
};
struct ContactMetrics {
  int contacts = 0;
  int bounces = 0;                         ///< contacts after the first
  double first_contact_s = 0.0;            ///< NaN if none
  double approach_velocity_rad_s = 0.0;    ///< omega_l at the first contact
  double impact_torque_Nm = 0.0;           ///< max |tau_s| from the first contact on
  double impact_external_torque_Nm = 0.0;  ///< max |tau_s - J_ln a_l| from the first contact on
  double time_to_rest_s = 0.0;        ///< from the first contact until |omega_l| stays below rest
  double final_velocity_rad_s = 0.0;  ///< mean omega_l over the last 5 %
  bool at_rest = false;
  /// The fastest motion away from the environment after the first contact, and its ratio to the
  /// approach velocity (a coefficient of restitution: 0 for a dead stop, near 1 for a bounce).
  double rebound_velocity_rad_s = 0.0;
  double restitution = 0.0;
  double final_distance_rad = 0.0;  ///< theta_c - theta_l at the end (> 0: off the environment)
};
/// The load velocity is taken from theta_l over 10 ms windows (it averages the quantisation).
ContactMetrics contact_metrics(std::span<const double> theta_l, std::span<const double> tau_s,
                               std::span<const double> a_l, double sample_rate_hz,
                               const ContactSpec& spec);

}  // namespace jointrig
