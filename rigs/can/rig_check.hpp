#pragma once
// The bring-up check of a CAN rig (`jointrig rig check`, POST /api/v1/rig/check): does every
// device answer, what is it, are its heartbeats on time, and do the signs follow
// rt_core/core/types.hpp? A sign that is wrong is the most common and the most dangerous mistake
// when a new joint is bolted in: a controller with a flipped encoder feeds back positively.
//
// Three parts, with two ways of owning the rig:
//  1. identify() (the rig to itself: before the loop runs, or while the daemon's loop is parked):
//     CiA 402: SDO uploads of 0x1018 (identity: vendor, product, revision, serial), 0x1008
//     (device name) and 0x100A (software version); ODrive: Get_Version. Request/response
//     exchanges that the tick cannot do (it waits for no answer), so they run off the loop, with
//     the drives kept fed by zero-torque bus periods (CanRig::sdo_read()).
//  2. The pulse, a run of the one loop (pulse_run()): with the controller "none" and the
//     disturbance actuator commanded zero torque, i_q^ref = +A for pulse_s, then -A for pulse_s
//     (which brings the joint back to rest), then zero. A = pulse_fraction * the peak torque /
//     K_t, the peak torque being K_t * limits.current_A (the joint's torque at the supervisor's
//     current limit; can.joint.torque_constant_Nm_A), for every codec: A = pulse_fraction *
//     limits.current_A. pulse_fraction <= 0.10 and pulse_s <= 0.1 s are the bound, so at most
//     10 % of the peak torque for at most 0.1 s in each direction. The supervisor watches
//     it as any run (limits, stale sensors, e-stop within one tick).
//  3. analyze(): from the recording, one row per channel, each against the commanded direction
//     (so that a flipped channel fails alone, named): positive i_q^ref must give positive i_q,
//     theta_m, omega_m, and (the load free, driven through the gear) positive theta_l, omega_l and
//     tau_s (tau_s accelerates the load positively, J_l a_l = tau_s); the encoders' scales must
//     agree (theta_l R_g / theta_m near 1); the disturbance actuator must hold zero torque. The
//     heartbeat rows compare the periods measured over the whole check with the profile's.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rigs/can/can_rig.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/loop/recording.hpp"
#include "rt_core/loop/rt_loop.hpp"

namespace jointrig {

struct RigCheckOptions {
  double pulse_fraction = 0.05;  ///< of the peak torque, (0, 0.10]
  double pulse_s = 0.04;         ///< each half of the pulse [s], [10 periods, 0.1 s]
  /// Throws FieldError naming the option ("pulse_fraction") for a value out of its range.
  void validate(double period_s) const;
};

struct RigCheckRow {
  enum class Result : std::uint8_t { pass, fail, skip };
  std::string check;    ///< "motor encoder sign"
  std::string channel;  ///< what it is about: "theta_m_rad (joint drive, node 1)"
  Result result = Result::fail;
  double value = 0.0;    ///< the measured value
  std::string unit;      ///< of value
  std::string expected;  ///< "> 0", "100 ms +- 50 %"
  std::string detail;    ///< what it means, and what to do when it failed
};

const char* to_string(RigCheckRow::Result r) noexcept;

struct RigCheckReport {
  std::string profile;
  std::vector<RigCheckRow> rows;
  double pulse_iq_A = 0.0;       ///< A
  double pulse_torque_Nm = 0.0;  ///< K_t A at the motor
  double peak_torque_Nm = 0.0;   ///< what pulse_fraction is of: K_t * limits.current_A [N m]
  double pulse_s = 0.0;          ///< each half
  [[nodiscard]] bool passed() const;
  /// The rows as a fixed-width text table, then "PASS" or "FAIL (n checks failed)".
  [[nodiscard]] std::string table() const;
};

class RigCheck {
 public:
  /// `rig` must be configured (its devices found: configure() throws otherwise).
  RigCheck(CanRig& rig, const RigProfile& profile, RigCheckOptions options);

  /// Starts the heartbeat window (any thread).
  void begin_heartbeats();
  /// The rig to itself: identity and firmware rows.
  void identify();
  /// The pulse as a run for the loop, recording into `recording` (which must outlive it).
  [[nodiscard]] std::unique_ptr<PreparedRun> pulse_run(Recording& recording) const;
  /// A recording with room for pulse_run()'s ticks.
  [[nodiscard]] Recording make_recording() const;
  /// The pulse's rows from its finished run.
  void analyze(const PreparedRun& run, const Recording& recording);
  /// Seconds the heartbeat window still needs to see three heartbeats of the slowest drive.
  [[nodiscard]] double heartbeat_time_left() const;
  /// Ends the heartbeat window: the heartbeat rows.
  void end_heartbeats();

  [[nodiscard]] const RigCheckReport& report() const { return report_; }
  RigCheckReport& report() { return report_; }

 private:
  void identify_drive(bool joint);
  CanRig& rig_;
  const RigProfile& profile_;
  RigCheckOptions options_;
  RigCheckReport report_;
  std::uint64_t ticks_ = 0;
  std::int64_t hb_start_ns_ = 0;
  CanRig::HeartbeatCount hb_start_[2];
};

/// The whole check on a rig that no loop owns (`jointrig rig check`): `rig` configured; this
/// activates it, identifies the devices, runs the pulse on its own RtLoop (with a supervisor of
/// the profile's limits) paced at the rig's period on the calling thread, waits out the
/// heartbeat window and deactivates the rig.
RigCheckReport run_rig_check(CanRig& rig, const RigProfile& profile,
                             const RigCheckOptions& options);

}  // namespace jointrig
