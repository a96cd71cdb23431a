#include "rigs/can/can_rig.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <thread>
#include <vector>

#include "rigs/can/can_emulator.hpp"
#include "rigs/can/odrive_can.hpp"
#include "rigs/sim/sim_rig.hpp"

namespace jointrig {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
using Codec = CanDeviceConfig::Codec;

enum Feedback : std::uint32_t {
  kJointA = 1u << 0,  // CiA 402 TPDO1 / ODrive Get_Encoder_Estimates
  kJointB = 1u << 1,  // CiA 402 TPDO2 / ODrive Get_Iq
  kDistA = 1u << 2,
  kDistB = 1u << 3,
  kTorque = 1u << 4,
  kAccel = 1u << 5,
};

std::int16_t permille(double torque_Nm, double rated_Nm) noexcept {
  const double p = std::nearbyint(1000.0 * torque_Nm / rated_Nm);
  return static_cast<std::int16_t>(std::clamp(p, -32768.0, 32767.0));
}

void sleep_s(double s) {
  std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

}  // namespace

CanRig::CanRig(const RigProfile& profile, std::unique_ptr<CanTransport> transport)
    : CanRig(profile, Opener{}) {
  transport_ = std::move(transport);
}

CanRig::CanRig(const RigProfile& profile, Opener open)
    : open_(std::move(open)), period_s_(profile.period_s), bus_load_(0.0) {
  if (!profile.has_can) {
    throw FieldError("can", profile.source + ": the CAN rig needs a [can] section in the profile");
  }
  cfg_ = profile.can;
  sim_ = emulated_plant_config(profile.sim);
  bus_load_ = bus_budget(cfg_, period_s_).load;
  joint_.cfg = &cfg_.joint;
  joint_.is_joint = true;
  disturbance_.cfg = &cfg_.disturbance;
  any_cia402_ = cfg_.joint.codec == Codec::cia402 || cfg_.disturbance.codec == Codec::cia402;
  expected_ = kJointA | kJointB | kDistA | kTorque;
  const auto& d = cfg_.disturbance;
  if ((d.codec == Codec::cia402 && d.velocity_feedback) ||
      (d.codec == Codec::odrive && d.torque_feedback)) {
    expected_ |= kDistB;
  }
  if (cfg_.accelerometer) expected_ |= kAccel;
  heartbeat_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(cfg_.heartbeat_period_s / period_s_)));
}

CanRig::~CanRig() {
  deactivate();
}

void CanRig::send(const CanFrame& f) noexcept {
  (void)transport_->send(f);
}

void CanRig::publish_health() noexcept {
  const CanCounters& c = transport_->counters();
  health_.frames_sent.store(c.frames_sent, std::memory_order_relaxed);
  health_.frames_received.store(c.frames_received, std::memory_order_relaxed);
  health_.send_failures.store(c.send_failures, std::memory_order_relaxed);
  health_.error_frames.store(c.error_frames, std::memory_order_relaxed);
  health_.tx_error_counter.store(c.tx_error_counter, std::memory_order_relaxed);
  health_.rx_error_counter.store(c.rx_error_counter, std::memory_order_relaxed);
  const auto state = static_cast<std::uint8_t>(transport_->bus_state());
  health_.bus_state.store(state, std::memory_order_relaxed);
  const auto raise = [](std::atomic<std::uint8_t>& peak, std::uint8_t v) noexcept {
    if (v > peak.load(std::memory_order_relaxed)) peak.store(v, std::memory_order_relaxed);
  };
  raise(health_.worst_bus_state, state);
  raise(health_.tx_error_counter_max, c.tx_error_counter);
  raise(health_.rx_error_counter_max, c.rx_error_counter);
}

bool CanRig::bus_health(RigBusHealth& out) const noexcept {
  constexpr auto r = std::memory_order_relaxed;
  const auto state_name = [](std::uint8_t s) noexcept -> std::string_view {
    return to_string(static_cast<CanBusState>(std::min<std::uint8_t>(s, 3)));
  };
  out.periods = health_.periods.load(r);
  out.complete_periods = health_.complete_periods.load(r);
  out.frames_sent = health_.frames_sent.load(r);
  out.frames_received = health_.frames_received.load(r);
  out.missing_frames = health_.missing_frames.load(r);
  out.late_frames = health_.late_frames.load(r);
  out.send_failures = health_.send_failures.load(r);
  out.error_frames = health_.error_frames.load(r);
  out.bus_state = state_name(health_.bus_state.load(r));
  out.worst_bus_state = state_name(health_.worst_bus_state.load(r));
  out.tx_error_counter = health_.tx_error_counter.load(r);
  out.rx_error_counter = health_.rx_error_counter.load(r);
  out.tx_error_counter_max = health_.tx_error_counter_max.load(r);
  out.rx_error_counter_max = health_.rx_error_counter_max.load(r);
  out.bus_load = bus_load_;
  out.bitrate_bit_s = static_cast<double>(cfg_.bitrate);
  return true;
}

void CanRig::reset_bus_health_peaks() noexcept {
  // The tick may store a value it read before this reset: a value of the moment of the reset,
  // so the peaks stay ones the run's bus had.
  constexpr auto r = std::memory_order_relaxed;
  health_.worst_bus_state.store(health_.bus_state.load(r), r);
  health_.tx_error_counter_max.store(health_.tx_error_counter.load(r), r);
  health_.rx_error_counter_max.store(health_.rx_error_counter.load(r), r);
}

void CanRig::dispatch(const CanFrame& f) noexcept {
  if (capture_armed_ && !captured_ && f.can_id() == capture_id_ && !f.extended() && !f.rtr() &&
      (f.can_id() & ~0x7FFu) == 0) {
    capture_ = f;
    captured_ = true;
    return;
  }
  for (Drive* d : {&joint_, &disturbance_}) {
    const CanDeviceConfig& c = *d->cfg;
    const std::uint8_t n = c.node_id;
    const std::uint32_t bit_a = d->is_joint ? kJointA : kDistA;
    const std::uint32_t bit_b = d->is_joint ? kJointB : kDistB;
    if (c.codec == Codec::cia402) {
      if (auto t = cia402::decode_tpdo1(f, n)) {
        d->state = cia402::drive_state(t->statusword);
        d->angle_rad = c.sign * t->position_counts / c.counts_per_turn * kTwoPi / c.gear_ratio;
        d->torque_or_current = c.sign * t->torque_permille / 1000.0 * c.rated_torque_Nm;
        got_ |= bit_a;
        return;
      }
      if (auto v = cia402::decode_tpdo2(f, n)) {
        d->velocity_rad_s = c.sign * *v / c.counts_per_turn * kTwoPi / c.gear_ratio;
        got_ |= bit_b;
        return;
      }
      if (auto h = cia402::decode_heartbeat(f, n)) {
        d->heartbeat_seen = true;
        d->heartbeats.fetch_add(1, std::memory_order_relaxed);
        d->last_heartbeat_ns.store(monotonic_ns(), std::memory_order_relaxed);
        return;
      }
    } else {
      if (auto e = odrive::decode_encoder_estimates(f, n)) {
        d->angle_rad = c.sign * e->pos_turns * kTwoPi / c.gear_ratio;
        d->velocity_rad_s = c.sign * e->vel_turns_s * kTwoPi / c.gear_ratio;
        got_ |= bit_a;
        return;
      }
      if (auto i = odrive::decode_iq(f, n)) {
        d->torque_or_current = c.sign * i->measured_A;
        got_ |= bit_b;
        return;
      }
      if (auto h = odrive::decode_heartbeat(f, n)) {
        d->heartbeat_seen = true;
        d->heartbeats.fetch_add(1, std::memory_order_relaxed);
        d->last_heartbeat_ns.store(monotonic_ns(), std::memory_order_relaxed);
        d->odrive_error = h->axis_error;
        d->odrive_state = static_cast<std::uint8_t>(h->axis_state);
        return;
      }
    }
  }
  if (auto v = decode_sensor(cfg_.torque_sensor, f)) {
    tau_s_Nm_ = *v;
    got_ |= kTorque;
    return;
  }
  if (cfg_.accelerometer) {
    if (auto v = decode_sensor(*cfg_.accelerometer, f)) {
      a_l_ = *v;
      got_ |= kAccel;
    }
  }
}

RigStatus CanRig::read(Sensors& out) noexcept {
  if (!transport_) return RigStatus::not_active;
  const std::int64_t start = monotonic_ns();
  const std::int64_t deadline = start + static_cast<std::int64_t>(cfg_.feedback_deadline_s * 1e9);
  CanFrame f;
  for (;;) {
    while ((got_ & expected_) != expected_ && transport_->receive(f)) dispatch(f);
    if ((got_ & expected_) == expected_) break;
    if (!transport_->wait(deadline)) {
      while ((got_ & expected_) != expected_ && transport_->receive(f)) dispatch(f);
      break;
    }
  }
  health_.last_wait_ns.store(
      static_cast<std::uint32_t>(std::min<std::int64_t>(monotonic_ns() - start, 0xFFFFFFFF)),
      std::memory_order_relaxed);
  health_.periods.fetch_add(1, std::memory_order_relaxed);
  const std::uint32_t missing = expected_ & ~got_;
  RigStatus status = RigStatus::ok;
  if (missing == 0) {
    health_.complete_periods.fetch_add(1, std::memory_order_relaxed);
    Sensors s;
    const CanDeviceConfig& j = cfg_.joint;
    s.theta_m_rad = joint_.angle_rad;
    s.omega_m_rad_s = joint_.velocity_rad_s;
    s.iq_A = j.codec == Codec::cia402 ? joint_.torque_or_current / j.torque_constant_Nm_A
                                      : joint_.torque_or_current;
    s.tau_s_Nm = tau_s_Nm_;
    s.theta_l_rad = disturbance_.angle_rad;
    s.valid = static_cast<std::uint32_t>(Channel::motor_angle) |
              static_cast<std::uint32_t>(Channel::motor_velocity) |
              static_cast<std::uint32_t>(Channel::current) |
              static_cast<std::uint32_t>(Channel::torsion_torque) |
              static_cast<std::uint32_t>(Channel::load_angle) |
              static_cast<std::uint32_t>(Channel::load_velocity);
    const CanDeviceConfig& d = cfg_.disturbance;
    if ((expected_ & kDistB) != 0) {
      s.omega_l_rad_s = disturbance_.velocity_rad_s;
      if (d.codec == Codec::odrive) {
        s.tau_d_Nm = disturbance_.torque_or_current * d.torque_constant_Nm_A * d.gear_ratio;
        s.valid |= static_cast<std::uint32_t>(Channel::disturbance_torque);
      }
    } else if (d.codec == Codec::odrive) {
      s.omega_l_rad_s = disturbance_.velocity_rad_s;
    } else {
      // No velocity PDO: the backward difference of the load angle over one period. The first
      // sample of an emulated run's fresh plant has none (as the simulated rig's first sample):
      // the angle before it was another plant's.
      if (emulator_) {
        const std::uint64_t g = emulator_->plant_generation();
        if (g != plant_generation_) have_prev_theta_l_ = false;
        plant_generation_ = g;
      }
      s.omega_l_rad_s =
          have_prev_theta_l_ ? (disturbance_.angle_rad - prev_theta_l_) / period_s_ : 0.0;
    }
    if (d.codec == Codec::cia402) {
      s.tau_d_Nm = disturbance_.torque_or_current * d.gear_ratio;
      s.valid |= static_cast<std::uint32_t>(Channel::disturbance_torque);
    }
    prev_theta_l_ = disturbance_.angle_rad;
    have_prev_theta_l_ = true;
    if (cfg_.accelerometer) {
      s.a_l_rad_s2 = a_l_;
      s.valid |= static_cast<std::uint32_t>(Channel::load_acceleration);
    }
    s.sequence = last_.sequence + 1;
    last_ = s;
  } else {
    std::uint64_t m = 0;
    for (std::uint32_t b = missing; b != 0; b &= b - 1) ++m;
    health_.missing_frames.fetch_add(m, std::memory_order_relaxed);
    status = RigStatus::stale;
  }
  got_ = 0;
  out = last_;
  publish_health();
  if (transport_->bus_state() == CanBusState::bus_off || !transport_->connected()) {
    return RigStatus::fault;
  }
  if (active_) {
    for (const Drive* d : {&joint_, &disturbance_}) {
      if (d->cfg->codec == Codec::cia402) {
        if (missing == 0 && d->state != cia402::DriveState::operation_enabled)
          return RigStatus::fault;
      } else if (d->odrive_error != 0 ||
                 (d->heartbeat_seen &&
                  d->odrive_state !=
                      static_cast<std::uint8_t>(odrive::AxisState::closed_loop_control))) {
        return RigStatus::fault;
      }
    }
  }
  return status;
}

void CanRig::send_commands(double iq_ref_A, double tau_d_Nm, bool enabled) noexcept {
  // Disturbance first, the joint last: an ODrive joint's command marks the period.
  for (Drive* d : {&disturbance_, &joint_}) {
    const CanDeviceConfig& c = *d->cfg;
    const double torque_Nm =
        d->is_joint ? c.sign * c.torque_constant_Nm_A * iq_ref_A : c.sign * tau_d_Nm / c.gear_ratio;
    if (c.codec == Codec::cia402) {
      const std::uint16_t cw = enabled
                                   ? cia402::kCwEnableOperation
                                   : cia402::controlword_toward(d->state, enabling_, d->last_cw);
      d->last_cw = cw;
      send(cia402::rpdo1(c.node_id, cw, enabled ? permille(torque_Nm, c.rated_torque_Nm) : 0));
    } else {
      send(odrive::set_input_torque(c.node_id, enabled ? static_cast<float>(torque_Nm) : 0.0F));
    }
  }
}

RigStatus CanRig::write(const Actuation& command) noexcept {
  if (!transport_) return RigStatus::not_active;
  // What came after the last read()'s deadline belongs to a period already gone.
  CanFrame f;
  while (transport_->receive(f)) {
    got_ = 0;
    dispatch(f);  // keeps drive states and heartbeats current
    if (got_ != 0) health_.late_frames.fetch_add(1, std::memory_order_relaxed);  // feedback only
    got_ = 0;
  }
  if (cfg_.torque_sensor.on_request)
    send(CanFrame::remote(cfg_.torque_sensor.id, cfg_.torque_sensor.length));
  if (cfg_.accelerometer && cfg_.accelerometer->on_request) {
    send(CanFrame::remote(cfg_.accelerometer->id, cfg_.accelerometer->length));
  }
  send_commands(command.iq_ref_A, command.tau_d_cmd_Nm, active_);
  if (any_cia402_ && tick_ % heartbeat_every_ == 0) {
    send(cia402::heartbeat(cfg_.master_node_id, cia402::NmtState::operational));
  }
  ++tick_;
  if (any_cia402_) send(cia402::sync());
  publish_health();
  if (transport_->bus_state() == CanBusState::bus_off || !transport_->connected()) {
    return RigStatus::fault;
  }
  return active_ ? RigStatus::ok : RigStatus::not_active;
}

void CanRig::deactivate() noexcept {
  if (!transport_ || (!active_ && stop_sent_)) return;
  active_ = false;
  stop_sent_ = true;
  for (Drive* d : {&disturbance_, &joint_}) {
    const CanDeviceConfig& c = *d->cfg;
    if (c.codec == Codec::cia402) {
      d->last_cw = cia402::kCwQuickStop;
      send(cia402::rpdo1(c.node_id, cia402::kCwQuickStop, 0));
    } else {
      send(odrive::set_input_torque(c.node_id, 0.0F));
      send(odrive::estop(c.node_id));
    }
  }
  publish_health();
}

void CanRig::sdo_write(const CanDeviceConfig& d, const cia402::SdoWrite& w) {
  std::vector<CanFrame> others;
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (!transport_->send(cia402::sdo_download(d.node_id, w))) {
      throw std::runtime_error("can: cannot send an SDO to node " + std::to_string(d.node_id));
    }
    const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(d.sdo_timeout_s * 1e9);
    CanFrame f;
    while (transport_->wait(deadline) || transport_->receive(f)) {
      while (transport_->receive(f)) {
        const auto r = cia402::decode_sdo_reply(f, d.node_id);
        if (!r) {
          dispatch(f);
          continue;
        }
        if (r->index != w.index || r->subindex != w.subindex) continue;
        if (r->kind == cia402::SdoReply::Kind::download_ok) return;
        char code[16];
        std::snprintf(code, sizeof code, "0x%08X", r->value);
        char obj[16];
        std::snprintf(obj, sizeof obj, "0x%04X:%u", w.index, w.subindex);
        throw std::runtime_error("can: node " + std::to_string(d.node_id) + " refused SDO " + obj +
                                 " (abort code " + code + ")");
      }
      if (monotonic_ns() >= deadline) break;
    }
  }
  char obj[16];
  std::snprintf(obj, sizeof obj, "0x%04X:%u", w.index, w.subindex);
  throw std::runtime_error("can: node " + std::to_string(d.node_id) + " did not answer SDO " + obj +
                           " within " + std::to_string(d.sdo_timeout_s) + " s (3 tries)");
}

void CanRig::configure() {
  if (!transport_) {
    if (!open_) throw std::runtime_error("can: the rig has no transport");
    transport_ = open_(*this);
  }
  std::vector<CanIdFilter> filters;
  for (const Drive* d : {&joint_, &disturbance_}) {
    const CanDeviceConfig& c = *d->cfg;
    if (c.codec == Codec::cia402) {
      for (std::uint32_t base : {cia402::kTpdo1, cia402::kTpdo2, cia402::kSdoResponse,
                                 cia402::kHeartbeat, cia402::kSyncId}) {
        filters.push_back({base + c.node_id, CAN_SFF_MASK});
      }
    } else {
      filters.push_back({static_cast<std::uint32_t>(c.node_id) << 5, 0x7E0});
    }
  }
  filters.push_back({cfg_.torque_sensor.id, CAN_SFF_MASK});
  if (cfg_.accelerometer) filters.push_back({cfg_.accelerometer->id, CAN_SFF_MASK});
  transport_->set_filters(filters);

  for (const Drive* d : {&joint_, &disturbance_}) {
    const CanDeviceConfig& c = *d->cfg;
    if (c.codec == Codec::cia402) {
      send(cia402::nmt(cia402::NmtCommand::enter_pre_operational, c.node_id));
      cia402::StartupConfig s;
      s.node = c.node_id;
      s.rated_torque_mNm = static_cast<std::uint32_t>(std::llround(c.rated_torque_Nm * 1000.0));
      s.velocity_pdo = c.velocity_feedback;
      s.heartbeat_producer_ms =
          static_cast<std::uint16_t>(std::llround(c.heartbeat_period_s * 1000.0));
      s.master_node = cfg_.master_node_id;
      s.heartbeat_consumer_ms =
          static_cast<std::uint16_t>(std::llround(c.heartbeat_timeout_s * 1000.0));
      for (const auto& w : cia402::startup_writes(s)) sdo_write(c, w);
      send(cia402::nmt(cia402::NmtCommand::start, c.node_id));
    } else {
      send(odrive::set_controller_mode(c.node_id, odrive::kControlModeTorque,
                                       odrive::kInputModePassthrough));
    }
  }
  // Every drive must be heard (heartbeat) within a few of its heartbeat periods.
  const double wait_s =
      3.0 * std::max(cfg_.joint.heartbeat_period_s, cfg_.disturbance.heartbeat_period_s) + 0.05;
  const bool heard = cycle_until(
      wait_s, false, [&] { return joint_.heartbeat_seen && disturbance_.heartbeat_seen; });
  if (!heard) {
    throw std::runtime_error(
        std::string("can: no heartbeat within ") + std::to_string(wait_s) + " s from " +
        (joint_.heartbeat_seen
             ? ""
             : "the joint drive (node " + std::to_string(cfg_.joint.node_id) + ") ") +
        (disturbance_.heartbeat_seen
             ? ""
             : "the disturbance drive (node " + std::to_string(cfg_.disturbance.node_id) + ")"));
  }
}

template <typename Done>
bool CanRig::cycle_until(double timeout_s, bool enable, Done done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  Sensors s;
  while (std::chrono::steady_clock::now() < until) {
    const bool was = active_;
    active_ = false;
    enabling_ = enable;
    (void)write(Actuation{});
    enabling_ = false;
    active_ = was;
    sleep_s(period_s_);
    (void)read(s);
    if (done()) return true;
  }
  return false;
}

void CanRig::activate() {
  if (!transport_) throw std::runtime_error("can: activate() before configure()");
  for (const Drive* d : {&joint_, &disturbance_}) {
    const CanDeviceConfig& c = *d->cfg;
    if (c.codec == Codec::odrive) {
      send(odrive::clear_errors(c.node_id));
      send(odrive::set_controller_mode(c.node_id, odrive::kControlModeTorque,
                                       odrive::kInputModePassthrough));
      send(odrive::set_input_torque(c.node_id, 0.0F));
      send(odrive::set_axis_state(c.node_id, odrive::AxisState::closed_loop_control));
    }
  }
  auto enabled = [&] {
    for (const Drive* d : {&joint_, &disturbance_}) {
      if (d->cfg->codec == Codec::cia402) {
        if (d->state != cia402::DriveState::operation_enabled) return false;
      } else if (d->odrive_error != 0 ||
                 d->odrive_state !=
                     static_cast<std::uint8_t>(odrive::AxisState::closed_loop_control)) {
        return false;
      }
    }
    return true;
  };
  const double timeout_s =
      1.0 + 2.0 * std::max(cfg_.joint.heartbeat_period_s, cfg_.disturbance.heartbeat_period_s);
  if (!cycle_until(timeout_s, true, enabled)) {
    throw std::runtime_error(std::string("can: the drives did not enable within ") +
                             std::to_string(timeout_s) + " s (joint: " +
                             (cfg_.joint.codec == Codec::cia402
                                  ? cia402::to_string(joint_.state)
                                  : "axis state " + std::to_string(joint_.odrive_state) +
                                        ", error " + std::to_string(joint_.odrive_error)) +
                             ", disturbance: " +
                             (cfg_.disturbance.codec == Codec::cia402
                                  ? cia402::to_string(disturbance_.state)
                                  : "axis state " + std::to_string(disturbance_.odrive_state) +
                                        ", error " + std::to_string(disturbance_.odrive_error)) +
                             ")");
  }
  active_ = true;
  stop_sent_ = false;
  // The loop's first write() sends the daemon's heartbeat: the drives' consumer time runs from
  // the last one of the enabling cycles above, and the loop may start tens of milliseconds later
  // (the real-time setup, mlockall); a heartbeat only every heartbeat_every_ ticks from an
  // arbitrary phase let the emulated drives time out at the loop's tick 17 (rig_fault at start).
  tick_ = 0;
}

namespace {
constexpr std::array<std::string_view, 7> kHealthChannels = {
    "can_frames_sent",  "can_frames_received", "can_missing_frames", "can_late_frames",
    "can_error_frames", "can_bus_state",       "can_read_wait_us"};
}  // namespace

std::span<const std::string_view> CanRig::channel_names() const {
  return kHealthChannels;
}

void CanRig::sample_channels(std::span<double> out) const noexcept {
  const auto r = std::memory_order_relaxed;
  const double v[kHealthChannels.size()] = {static_cast<double>(health_.frames_sent.load(r)),
                                            static_cast<double>(health_.frames_received.load(r)),
                                            static_cast<double>(health_.missing_frames.load(r)),
                                            static_cast<double>(health_.late_frames.load(r)),
                                            static_cast<double>(health_.error_frames.load(r)),
                                            static_cast<double>(health_.bus_state.load(r)),
                                            health_.last_wait_ns.load(r) / 1e3};
  for (std::size_t i = 0; i < out.size() && i < kHealthChannels.size(); ++i) out[i] = v[i];
}

CanRig::HeartbeatCount CanRig::heartbeats(bool joint) const noexcept {
  const Drive& d = joint ? joint_ : disturbance_;
  return {d.heartbeats.load(std::memory_order_relaxed),
          d.last_heartbeat_ns.load(std::memory_order_relaxed)};
}

void CanRig::idle_for(double seconds) {
  if (!transport_) throw std::runtime_error("can: the rig is not configured");
  (void)cycle_until(seconds, active_, [] { return false; });
}

template <typename Request>
std::optional<CanFrame> CanRig::exchange(std::uint32_t reply_id, double timeout_s,
                                         Request send_request) {
  if (!transport_) throw std::runtime_error("can: the rig is not configured");
  capture_id_ = reply_id;
  captured_ = false;
  capture_armed_ = true;
  send_request();
  const bool got = cycle_until(timeout_s, active_, [&] { return captured_; });
  capture_armed_ = false;
  if (!got) return std::nullopt;
  return capture_;
}

CanRig::SdoRead CanRig::sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                                 double timeout_s) {
  SdoRead out;
  const std::uint32_t reply_id = cia402::kSdoResponse + node;
  auto first =
      exchange(reply_id, timeout_s, [&] { send(cia402::sdo_upload(node, index, subindex)); });
  if (!first) return out;
  const auto r = cia402::decode_sdo_reply(*first, node);
  if (!r) return out;
  if (r->kind == cia402::SdoReply::Kind::abort) {
    out.kind = SdoRead::Kind::abort;
    out.value = r->value;
    return out;
  }
  if (r->kind == cia402::SdoReply::Kind::upload_data) {
    out.kind = SdoRead::Kind::value;
    out.value = r->value;
    return out;
  }
  if (r->kind != cia402::SdoReply::Kind::upload_segmented) return out;
  // At most 64 segments (448 bytes): more is not a name or a version string.
  bool toggle = false;
  for (int i = 0; i < 64; ++i) {
    auto f = exchange(reply_id, timeout_s,
                      [&] { send(cia402::sdo_upload_segment_request(node, toggle)); });
    if (!f) return out;
    if (auto a = cia402::decode_sdo_reply(*f, node);
        a && a->kind == cia402::SdoReply::Kind::abort) {
      out.kind = SdoRead::Kind::abort;
      out.value = a->value;
      return out;
    }
    const auto seg = cia402::decode_sdo_segment(*f, node);
    if (!seg || seg->toggle != toggle) return out;
    out.text.append(reinterpret_cast<const char*>(seg->data), seg->length);
    if (seg->last) {
      while (!out.text.empty() && out.text.back() == '\0') out.text.pop_back();
      out.kind = SdoRead::Kind::text;
      return out;
    }
    toggle = !toggle;
  }
  return out;
}

std::optional<odrive::Version> CanRig::odrive_version(std::uint8_t node, double timeout_s) {
  auto f = exchange(odrive::frame_id(node, odrive::Cmd::get_version), timeout_s,
                    [&] { send(odrive::request(node, odrive::Cmd::get_version)); });
  if (!f) return std::nullopt;
  return odrive::decode_version(*f, node);
}

void CanRig::attach(std::shared_ptr<CanEmulator> emulator) {
  emulator_ = std::move(emulator);
}

namespace {
class EmulatedRunState final : public RigRunState {
 public:
  explicit EmulatedRunState(std::unique_ptr<SimRig> plant) : plant_(std::move(plant)) {}
  [[nodiscard]] std::uint64_t seed() const override {
    return plant_ ? plant_->config().seed : seed_;
  }
  std::unique_ptr<SimRig>& plant() noexcept { return plant_; }
  std::uint64_t seed_ = 0;

 private:
  std::unique_ptr<SimRig> plant_;
};
}  // namespace

std::unique_ptr<RigRunState> CanRig::prepare_run(std::span<const RigSetting> settings) const {
  if (!emulator_) return Rig::prepare_run(settings);  // hardware: every setting refused
  auto plant = std::make_unique<SimRig>(with_settings(sim_, settings), period_s_);
  plant->configure();
  plant->activate();
  return std::make_unique<EmulatedRunState>(std::move(plant));
}

void CanRig::begin_run(std::unique_ptr<RigRunState>& state) noexcept {
  if (!state || !emulator_) return;
  auto& s = static_cast<EmulatedRunState&>(*state);  // only prepare_run() makes them
  s.seed_ = s.plant()->config().seed;
  if (emulator_->hand_plant(s.plant().get())) (void)s.plant().release();
}

std::unique_ptr<Rig> make_can_rig(const RigProfile& profile) {
  return std::make_unique<CanRig>(profile, [](CanRig& rig) -> std::unique_ptr<CanTransport> {
    const CanConfig& c = rig.config();
    if (c.interface.rfind("unix:", 0) == 0) {
      return connect_seqpacket(c.interface.substr(5), c.fd, 5.0);
    }
    return open_socketcan(c.interface, c.fd);
  });
}

std::unique_ptr<Rig> make_emulated_can_rig(const RigProfile& profile, int emulator_priority) {
  return std::make_unique<CanRig>(
      profile, [profile, emulator_priority](CanRig& rig) -> std::unique_ptr<CanTransport> {
        auto [rig_end, device_end] = seqpacket_pair(profile.can.fd);
        auto emulator = std::make_shared<CanEmulator>(profile, std::move(device_end));
        // What the emulated devices do (a heartbeat timeout, a quick stop) goes to the daemon's
        // standard error, as `jointrig emulate` prints it: the emulator's thread, not the tick.
        emulator->on_event([](const std::string& line) {
          std::fprintf(stderr, "can emulator: %s\n", line.c_str());
        });
        emulator->start(emulator_priority);
        rig.attach(std::move(emulator));
        return std::move(rig_end);
      });
}

}  // namespace jointrig
