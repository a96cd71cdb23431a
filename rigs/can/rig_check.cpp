#include "rigs/can/rig_check.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>
#include <stdexcept>
#include <thread>

#include "rigs/can/can_emulator.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/core/field_error.hpp"
#include "rt_core/loop/rt_thread.hpp"
#include "rt_core/loop/signals.hpp"
#include "rt_core/loop/supervisor.hpp"
#include "rt_core/loop/timing_stats.hpp"

namespace jointrig {

namespace {

using Codec = CanDeviceConfig::Codec;
using Result = RigCheckRow::Result;
constexpr double kBaselineS = 0.05;  // zero command before the pulse [s]
constexpr double kTailS = 0.1;       // zero command after it [s]

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", v);
  return b;
}

std::string drive_name(const CanDeviceConfig& c, bool joint) {
  return std::string(joint ? "joint drive" : "disturbance drive") + " (" +
         (c.codec == Codec::cia402 ? "CiA 402" : "ODrive") + ", node " + std::to_string(c.node_id) +
         ")";
}

double mean(std::span<const double> x, std::size_t from, std::size_t to) {
  to = std::min(to, x.size());
  if (from >= to) return 0.0;
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += x[i];
  return s / static_cast<double>(to - from);
}

double stddev(std::span<const double> x, std::size_t from, std::size_t to) {
  to = std::min(to, x.size());
  if (to <= from + 1) return 0.0;
  const double m = mean(x, from, to);
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += (x[i] - m) * (x[i] - m);
  return std::sqrt(s / static_cast<double>(to - from - 1));
}

// The pulse's basis, the same for every codec: the joint's torque at the supervisor's current
// limit. (A CiA 402 drive's rated torque, 0x6076, was the basis before: it sets the torque's
// resolution, per mille of it, and a fine resolution then made the pulse too weak to move the
// joint past its friction.)
double peak_torque(const RigProfile& p) {
  return p.can.joint.torque_constant_Nm_A * p.limits.current_A;
}

}  // namespace

const char* to_string(RigCheckRow::Result r) noexcept {
  switch (r) {
    case Result::pass:
      return "pass";
    case Result::fail:
      return "fail";
    case Result::skip:
      return "skip";
  }
  return "fail";
}

void RigCheckOptions::validate(double period_s) const {
  if (!std::isfinite(pulse_fraction) || pulse_fraction <= 0.0 || pulse_fraction > 0.10) {
    throw FieldError("pulse_fraction",
                     "pulse_fraction: must be in (0, 0.10] of the peak torque, got " +
                         fmt("%g", pulse_fraction));
  }
  if (!std::isfinite(pulse_s) || pulse_s < 10.0 * period_s - 1e-12 || pulse_s > 0.1) {
    throw FieldError("pulse_s", "pulse_s: must be in [" + fmt("%g", 10.0 * period_s) +
                                    ", 0.1] s (10 periods .. 0.1 s), got " + fmt("%g", pulse_s));
  }
}

bool RigCheckReport::passed() const {
  return !rows.empty() && std::none_of(rows.begin(), rows.end(),
                                       [](const auto& r) { return r.result == Result::fail; });
}

std::string RigCheckReport::table() const {
  std::size_t wc = 5;
  std::size_t wch = 7;
  std::vector<std::string> values;
  std::size_t wv = 8;
  for (const auto& r : rows) {
    wc = std::max(wc, r.check.size());
    wch = std::max(wch, r.channel.size());
    values.push_back(r.unit == "text" ? "" : fmt("%.4g", r.value) + " " + r.unit);
    wv = std::max(wv, values.back().size());
  }
  auto pad = [](std::string s, std::size_t w) {
    s.resize(std::max(w, s.size()), ' ');
    return s;
  };
  std::string out = pad("check", wc) + "  " + pad("channel", wch) + "  result  " +
                    pad("measured", wv) + "  expected\n";
  std::size_t failed = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    if (r.result == Result::fail) ++failed;
    out += pad(r.check, wc) + "  " + pad(r.channel, wch) + "  " + pad(to_string(r.result), 6) +
           "  " + pad(values[i], wv) + "  " + r.expected + "\n";
    if (!r.detail.empty()) out += pad("", wc) + "  " + r.detail + "\n";
  }
  char head[200];
  std::snprintf(head, sizeof head,
                "pulse: i_q^ref = +-%.4g A (%.4g N m at the motor, %.1f %% of %.4g N m) for %.0f "
                "ms each way\n",
                pulse_iq_A, pulse_torque_Nm, 100.0 * pulse_torque_Nm / peak_torque_Nm,
                peak_torque_Nm, pulse_s * 1e3);
  out += head;
  out += passed() ? "PASS\n"
                  : "FAIL (" + std::to_string(failed) + " of " + std::to_string(rows.size()) +
                        " checks failed)\n";
  return out;
}

RigCheck::RigCheck(CanRig& rig, const RigProfile& profile, RigCheckOptions options)
    : rig_(rig), profile_(profile), options_(options) {
  options_.validate(rig.period_s());
  report_.profile = profile.name;
  report_.peak_torque_Nm = peak_torque(profile);
  report_.pulse_torque_Nm = options_.pulse_fraction * report_.peak_torque_Nm;
  report_.pulse_iq_A = report_.pulse_torque_Nm / profile.can.joint.torque_constant_Nm_A;
  report_.pulse_s = options_.pulse_s;
  ticks_ = static_cast<std::uint64_t>(
      std::llround((kBaselineS + 2.0 * options_.pulse_s + kTailS) / rig.period_s()));
}

void RigCheck::begin_heartbeats() {
  hb_start_ns_ = monotonic_ns();
  hb_start_[0] = rig_.heartbeats(true);
  hb_start_[1] = rig_.heartbeats(false);
}

double RigCheck::heartbeat_time_left() const {
  const double slowest =
      std::max(profile_.can.joint.heartbeat_period_s, profile_.can.disturbance.heartbeat_period_s);
  const double elapsed = static_cast<double>(monotonic_ns() - hb_start_ns_) / 1e9;
  return std::max(0.0, 3.5 * slowest - elapsed);
}

void RigCheck::end_heartbeats() {
  for (int i = 0; i < 2; ++i) {
    const bool joint = i == 0;
    const CanDeviceConfig& c = joint ? profile_.can.joint : profile_.can.disturbance;
    const CanRig::HeartbeatCount now = rig_.heartbeats(joint);
    RigCheckRow r;
    r.check = "heartbeat period";
    r.channel = drive_name(c, joint);
    r.unit = "ms";
    r.expected = fmt("%.0f ms +- 50 %%", c.heartbeat_period_s * 1e3);
    const std::uint64_t n = now.count - hb_start_[i].count;
    if (n < 2 || hb_start_[i].count == 0) {
      r.result = Result::fail;
      r.value = static_cast<double>(n);
      r.unit = "beats";
      r.detail = "fewer than 2 heartbeats in " +
                 fmt("%.0f", static_cast<double>(monotonic_ns() - hb_start_ns_) / 1e6) +
                 " ms: set the drive's heartbeat producer time (0x1017; ODrive "
                 "heartbeat_msg_rate_ms) to can." +
                 std::string(joint ? "joint" : "disturbance") + ".heartbeat_period_s";
    } else {
      const double period_ms =
          static_cast<double>(now.last_ns - hb_start_[i].last_ns) / 1e6 / static_cast<double>(n);
      r.value = period_ms;
      const bool ok =
          std::abs(period_ms - c.heartbeat_period_s * 1e3) <= 0.5 * c.heartbeat_period_s * 1e3;
      r.result = ok ? Result::pass : Result::fail;
      r.detail = std::to_string(n) + " heartbeats";
      if (!ok) {
        r.detail += ": the drive's heartbeat period differs from can." +
                    std::string(joint ? "joint" : "disturbance") + ".heartbeat_period_s";
      }
    }
    report_.rows.push_back(std::move(r));
  }
}

void RigCheck::identify() {
  identify_drive(true);
  identify_drive(false);
}

void RigCheck::identify_drive(bool joint) {
  const CanDeviceConfig& c = joint ? profile_.can.joint : profile_.can.disturbance;
  const std::string who = drive_name(c, joint);
  const double timeout = std::max(c.sdo_timeout_s, 5.0 * rig_.period_s());
  if (c.codec == Codec::odrive) {
    RigCheckRow r{"firmware (Get_Version)", who, Result::skip, 0.0, "text", "an answer", ""};
    if (auto v = rig_.odrive_version(c.node_id, timeout)) {
      r.result = Result::pass;
      r.detail = "firmware " + std::to_string(v->fw_major) + "." + std::to_string(v->fw_minor) +
                 "." + std::to_string(v->fw_revision) + (v->fw_unreleased != 0 ? "-dev" : "") +
                 ", hardware " + std::to_string(v->hw_major) + "." + std::to_string(v->hw_minor) +
                 "-" + std::to_string(v->hw_variant) + ", protocol " + std::to_string(v->protocol);
    } else {
      r.detail = "no answer to Get_Version (firmware before 0.6 has none): not checked";
    }
    report_.rows.push_back(std::move(r));
    return;
  }
  // 0x1018 identity: vendor id (mandatory), product code, revision, serial number.
  RigCheckRow id{"identity (0x1018)", who, Result::fail, 0.0, "text", "vendor id answered", ""};
  const auto vendor = rig_.sdo_read(c.node_id, 0x1018, 1, timeout);
  if (vendor.kind == CanRig::SdoRead::Kind::value) {
    id.result = Result::pass;
    id.detail = "vendor " + hex32(vendor.value);
    const char* names[] = {"product", "revision", "serial"};
    for (std::uint8_t sub = 2; sub <= 4; ++sub) {
      const auto v = rig_.sdo_read(c.node_id, 0x1018, sub, timeout);
      id.detail += std::string(", ") + names[sub - 2] + " " +
                   (v.kind == CanRig::SdoRead::Kind::value ? hex32(v.value) : "-");
    }
  } else if (vendor.kind == CanRig::SdoRead::Kind::abort) {
    id.detail = "SDO abort " + hex32(vendor.value) + " on 0x1018:1 (mandatory in CiA 301)";
  } else {
    id.detail = "no SDO answer within " + fmt("%.0f", timeout * 1e3) + " ms: check can." +
                std::string(joint ? "joint" : "disturbance") + ".node_id";
  }
  report_.rows.push_back(std::move(id));
  struct Text {
    const char* check;
    std::uint16_t index;
  };
  for (const Text t :
       {Text{"device name (0x1008)", 0x1008}, Text{"software version (0x100A)", 0x100A}}) {
    RigCheckRow r{t.check, who, Result::skip, 0.0, "text", "answered or not provided", ""};
    const auto v = rig_.sdo_read(c.node_id, t.index, 0, timeout);
    switch (v.kind) {
      case CanRig::SdoRead::Kind::text:
        r.result = Result::pass;
        r.detail = "\"" + v.text + "\"";
        break;
      case CanRig::SdoRead::Kind::value:
        r.result = Result::pass;
        r.detail = hex32(v.value);
        break;
      case CanRig::SdoRead::Kind::abort:
        r.detail = "not provided (SDO abort " + hex32(v.value) + ")";
        break;
      case CanRig::SdoRead::Kind::timeout:
        r.result = Result::fail;
        r.detail = "no SDO answer within " + fmt("%.0f", timeout * 1e3) + " ms";
        break;
    }
    report_.rows.push_back(std::move(r));
  }
}

Recording RigCheck::make_recording() const {
  return Recording(recording_channels(rig_.channels()), ticks_, rig_.period_s());
}

std::unique_ptr<PreparedRun> RigCheck::pulse_run(Recording& recording) const {
  const double a = report_.pulse_iq_A;
  const double t = options_.pulse_s;
  ExperimentSignals sig;
  sig.reference = Signal::constant(0.0);
  sig.disturbance_Nm = Signal::constant(0.0);  // the disturbance actuator holds zero torque
  sig.current_excitation_A =
      Signal::sum({Signal::pulse(a, kBaselineS, t), Signal::pulse(-a, kBaselineS + t, t)});
  auto controller = std::make_unique<Controller>(
      make_controller(ControllerSpec{"none", {}, {}}, profile_.plant, rig_.period_s()));
  auto run = std::make_unique<PreparedRun>(std::move(controller), std::move(sig), ticks_);
  run->instability_trip = false;  // a pulse is not an oscillation
  // The emulated joint is free, as a real one must be for the check (no wall, no hand).
  std::vector<RigSetting> settings;
  if (rig_.emulator() != nullptr) {
    RigSetting free;
    free.key = "environment.mode";
    free.kind = RigSetting::Kind::string;
    free.text = "none";
    settings.push_back(free);
  }
  run->rig_state = rig_.prepare_run(settings);
  run->recording = &recording;
  return run;
}

void RigCheck::analyze(const PreparedRun& run, const Recording& rec) {
  const CanConfig& can = profile_.can;
  const std::string jd = drive_name(can.joint, true);
  const std::string dd = drive_name(can.disturbance, false);
  const double ts = rig_.period_s();
  const auto k0 = static_cast<std::size_t>(std::llround(kBaselineS / ts));
  const auto kh = static_cast<std::size_t>(std::llround(options_.pulse_s / ts));
  const std::size_t k1 = k0 + kh;      // end of the positive half
  const std::size_t k2 = k0 + 2 * kh;  // end of the negative half
  if (run.outcome.end != LoopOutcome::End::completed || rec.rows() <= k2) {
    RigCheckRow r{"pulse run",
                  "loop",
                  Result::fail,
                  static_cast<double>(rec.rows()),
                  "ticks",
                  std::to_string(k2 + 1) + " ticks, completed",
                  ""};
    r.detail = run.outcome.end == LoopOutcome::End::tripped
                   ? std::string("tripped: ") + to_string(run.outcome.trip.reason) + " (value " +
                         fmt("%g", run.outcome.trip.value) + ")"
                   : "ended early";
    if (run.outcome.end == LoopOutcome::End::tripped &&
        run.outcome.trip.reason == TripReason::rig_fault) {
      for (const bool joint : {true, false}) {
        const CanDeviceConfig& c = joint ? can.joint : can.disturbance;
        if (c.codec != Codec::cia402) continue;
        r.detail += std::string(joint ? "; joint drive " : "; disturbance drive ") +
                    cia402::to_string(joint ? rig_.joint_state() : rig_.disturbance_state());
      }
    }
    report_.rows.push_back(std::move(r));
    return;
  }
  auto ch = [&](const char* name) { return rec.channel(name); };
  const auto iq = ch("iq_A");
  const auto thm = ch("theta_m_rad");
  const auto om = ch("omega_m_rad_s");
  const auto ts_ = ch("tau_s_Nm");
  const auto thl = ch("theta_l_rad");
  const auto ol = ch("omega_l_rad_s");
  const auto td = ch("tau_d_Nm");
  auto sign_row = [&](std::string check, std::string channel, double v, std::string unit,
                      double min_abs, std::string if_wrong) {
    RigCheckRow r{std::move(check), std::move(channel), Result::fail, v, std::move(unit), "", ""};
    r.expected = "> " + fmt("%.3g", min_abs);
    if (v > min_abs) {
      r.result = Result::pass;
    } else if (v < -min_abs) {
      r.detail = "wrong sign: " + std::move(if_wrong);
    } else {
      r.detail =
          "too small to tell: is the joint free to move (no wall, no brake)? A larger pulse: "
          "pulse_fraction up to 0.10, pulse_s up to 0.1 s";
    }
    report_.rows.push_back(std::move(r));
  };
  const std::string jkey = "can.joint.sign";
  const std::string polarity = can.joint.codec == Codec::cia402
                                   ? "polarity (0x607E) or encoder direction"
                                   : "encoder direction (recalibrate the ODrive's encoder)";
  const std::string dkey = "can.disturbance.sign";
  // i_q: the mean over the second quarter of each half (the current loop settled).
  const double iq_pos = mean(iq, k0 + kh / 2, k1);
  const double iq_neg = mean(iq, k1 + kh / 2, k2);
  sign_row("current sign", "iq_A, " + jd, 0.5 * (iq_pos - iq_neg), "A", 0.25 * report_.pulse_iq_A,
           "the drive's measured current runs against its command; check the drive's current "
           "sensing or phase order");
  const double dthm = thm[k1] - thm[k0];
  sign_row("motor encoder sign", "theta_m_rad, " + jd, dthm, "rad", 1e-4,
           "the joint drive's position feedback runs against its own torque: fix the drive's " +
               polarity + "; " + jkey + " flips command and feedback together and cannot fix this");
  const double om_end = om[k1] - mean(om, 0, k0);
  sign_row(
      "motor velocity sign", "omega_m_rad_s, " + jd, om_end, "rad/s", 1e-3,
      "the joint drive's velocity feedback runs against its torque: fix the drive's " + polarity);
  const double dthl = thl[k1] - thl[k0];
  sign_row("load encoder sign", "theta_l_rad, " + dd, dthl, "rad", 1e-6,
           "positive i_q turned the load negative: flip " + dkey +
               " (it flips the disturbance drive's command and feedback together)");
  const double ol_end = ol[k1] - mean(ol, 0, k0);
  sign_row("load velocity sign", "omega_l_rad_s, " + dd, ol_end, "rad/s", 1e-4,
           "omega_l runs against the commanded motion: flip " + dkey);
  // tau_s: the free load is accelerated by the gear output and then braked: the mean over the
  // positive half minus that over the negative half, against the baseline's noise.
  const double sigma = stddev(ts_, 0, k0);
  const double tau = 0.5 * (mean(ts_, k0, k1) - mean(ts_, k1, k2));
  sign_row("torque sensor sign", "tau_s_Nm, torque sensor id " + hex32(can.torque_sensor.id), tau,
           "N m", std::max(3.0 * sigma / std::sqrt(static_cast<double>(kh)), 1e-3),
           "tau_s is negative while the gear accelerates the load: flip can.torque_sensor.sign");
  // The encoders' scales: theta_l R_g / theta_m near 1 when the joint is free (the twist is
  // small); a wrong counts_per_turn or gear_ratio shows here, a sign does not (|.|).
  RigCheckRow scale{
      "encoder scales", "theta_l_rad * R_g / theta_m_rad", Result::fail, 0.0, "", "0.5 .. 1.5", ""};
  if (std::abs(dthm) > 1e-4) {
    scale.value = std::abs(dthl) * profile_.plant.Rg / std::abs(dthm);
    scale.result = scale.value >= 0.5 && scale.value <= 1.5 ? Result::pass : Result::fail;
    if (scale.result == Result::fail) {
      scale.detail =
          "the encoders disagree on how far the joint moved: check counts_per_turn and "
          "gear_ratio of can.joint and can.disturbance, and [plant] Rg";
    }
  } else {
    scale.detail = "the motor did not move";
  }
  report_.rows.push_back(std::move(scale));
  // The disturbance actuator was commanded zero: its torque must stay near zero.
  const bool td_measured =
      can.disturbance.codec == Codec::cia402 || can.disturbance.torque_feedback;
  RigCheckRow hold{"disturbance holds zero", "tau_d_Nm, " + dd, Result::skip, 0.0, "N m", "", ""};
  const double td_bound = std::max(0.05 * profile_.limits.disturbance_torque_Nm, 0.05);
  hold.expected = "|tau_d| <= " + fmt("%.3g", td_bound);
  if (td_measured) {
    double peak = 0.0;
    for (std::size_t k = k0; k < k2 && k < td.size(); ++k) peak = std::max(peak, std::abs(td[k]));
    hold.value = peak;
    hold.result = peak <= td_bound ? Result::pass : Result::fail;
    if (hold.result == Result::fail) {
      hold.detail = "the disturbance drive produced torque while commanded zero";
    }
  } else {
    hold.detail = "tau_d is not measured by this profile";
  }
  report_.rows.push_back(std::move(hold));
}

RigCheckReport run_rig_check(CanRig& rig, const RigProfile& profile,
                             const RigCheckOptions& options) {
  RigCheck check(rig, profile, options);
  // Everything the pulse needs is made first: between identify()'s bus periods and the loop's
  // first tick nothing may keep the rig silent, or the drives' heartbeat consumer (50 ms on the
  // example profiles) stops them.
  SafetySignals signals;
  SupervisorParams sp = SupervisorParams::for_limits(profile.limits, rig.period_s());
  sp.watchdog_timeout_s = 0.0;
  Supervisor supervisor(sp, signals);
  Recording recording = check.make_recording();
  auto run = check.pulse_run(recording);
  check.begin_heartbeats();
  rig.activate();
  check.identify();
  {
    RtLoop loop(rig, supervisor, nullptr, false);
    if (!loop.submit(run.get())) throw std::logic_error("rig check: the loop has a run pending");
    bool done = false;
    auto tick = [&](const TickInfo& info) noexcept {
      (void)loop.tick(info.wake_ns);
      if (loop.take_finished() == run.get()) done = true;
      return done ? TickNext::stop : TickNext::go;
    };
    LoopConfig lc;
    lc.period_s = rig.period_s();
    lc.paced = true;
    lc.lock_memory = false;
    MonotonicClock clock;
    TimingStats stats;
    const std::atomic<bool> stop{false};
    (void)run_loop(clock, lc, TickFn(tick), stats, stop);
  }
  check.analyze(*run, recording);
  if (const double left = check.heartbeat_time_left(); left > 0.0) rig.idle_for(left);
  check.end_heartbeats();
  rig.deactivate();
  return check.report();
}

}  // namespace jointrig
