#include "rigs/can/can_emulator.hpp"

#include <linux/can/error.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "rigs/can/cia402.hpp"
#include "rigs/can/odrive_can.hpp"
#include "rigs/sim/sim_rig.hpp"

namespace jointrig {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
using Codec = CanDeviceConfig::Codec;
}  // namespace

struct CanEmulator::Impl {
  struct Device {
    const CanDeviceConfig* cfg = nullptr;
    bool is_joint = false;
    // CiA 402
    cia402::NmtState nmt = cia402::NmtState::pre_operational;
    cia402::DriveState state = cia402::DriveState::switch_on_disabled;
    std::uint16_t last_cw = 0;
    std::int16_t target_permille = 0;
    std::uint16_t consumer_ms = 0;
    std::uint16_t producer_ms = 100;
    // ODrive
    odrive::AxisState axis = odrive::AxisState::idle;
    std::uint32_t axis_error = 0;
    float target_Nm = 0.0F;
    std::int64_t last_command_ns = 0;
    std::int64_t last_heartbeat_sent_ns = 0;

    [[nodiscard]] bool enabled() const {
      return cfg->codec == Codec::cia402 ? state == cia402::DriveState::operation_enabled
                                         : axis == odrive::AxisState::closed_loop_control;
    }
    /// The torque the drive applies [N m, its own direction].
    [[nodiscard]] double torque_Nm() const {
      if (!enabled()) return 0.0;
      return cfg->codec == Codec::cia402 ? target_permille / 1000.0 * cfg->rated_torque_Nm
                                         : static_cast<double>(target_Nm);
    }
  };

  Impl(const RigProfile& p, std::unique_ptr<CanTransport> b)
      : profile(p),
        cfg(p.can),
        bus(std::move(b)),
        plant(std::make_unique<SimRig>(emulated_plant_config(p.sim), p.period_s)) {
    joint.cfg = &cfg.joint;
    joint.is_joint = true;
    dist.cfg = &cfg.disturbance;
    plant->configure();
    plant->activate();
    (void)plant->read(sample);
    const std::int64_t now = monotonic_ns();
    joint.last_command_ns = dist.last_command_ns = master_heartbeat_ns = now;
  }

  RigProfile profile;
  CanConfig cfg;
  std::unique_ptr<CanTransport> bus;
  std::unique_ptr<SimRig> plant;
  Sensors sample;
  Device joint;
  Device dist;
  std::int64_t master_heartbeat_ns = 0;
  bool master_heard = false;
  // One period's feedback frames: at most two per drive, the torque sensor and the accelerometer.
  // Fixed, like the ring of periods that wait out CanFaults::delay_periods, so that a period
  // allocates nothing: this thread runs at SCHED_FIFO and shares malloc's arenas with the
  // daemon's normal threads, and an allocation could wait for an arena lock that a preempted
  // thread holds.
  struct PeriodFrames {
    std::array<CanFrame, 8> frames;
    std::size_t n = 0;
    void push_back(const CanFrame& f) {
      if (n < frames.size()) frames[n++] = f;
    }
    CanFrame* begin() { return frames.data(); }
    CanFrame* end() { return frames.data() + n; }
  };
  std::array<PeriodFrames, CanFaults::kMaxDelayPeriods + 1> delayed;
  std::size_t delayed_head = 0;   // the oldest period waiting
  std::size_t delayed_count = 0;  // periods waiting
  CanEmulator* owner = nullptr;

  void send(const CanFrame& f) { (void)bus->send(f); }

  std::int32_t counts(double angle_rad, const Device& d, bool flip) const {
    const double s = d.cfg->sign * (flip ? -1.0 : 1.0);
    return static_cast<std::int32_t>(
        std::llround(s * angle_rad * d.cfg->gear_ratio / kTwoPi * d.cfg->counts_per_turn));
  }

  [[nodiscard]] double torque_sensor_value() const {
    return owner->faults().flip_torque_sensor.load() ? -sample.tau_s_Nm : sample.tau_s_Nm;
  }

  // A segmented SDO upload in progress (0x1008 device name, 0x100A software version).
  std::string upload_text;
  std::size_t upload_pos = 0;
  std::uint8_t upload_node = 0;

  // The feedback of one period, sampled now.
  void feedback(PeriodFrames& out) {
    const CanFaults& fl = owner->faults();
    for (Device* d : {&joint, &dist}) {
      const CanDeviceConfig& c = *d->cfg;
      const double angle = d->is_joint ? sample.theta_m_rad : sample.theta_l_rad;
      const double vel = d->is_joint ? sample.omega_m_rad_s : sample.omega_l_rad_s;
      const bool flip = d->is_joint ? fl.flip_joint_encoder.load() : fl.flip_load_encoder.load();
      const double s = c.sign * (flip ? -1.0 : 1.0);
      if (c.codec == Codec::cia402) {
        if (d->nmt != cia402::NmtState::operational) continue;
        // Torque actual: the joint's K_t i_q, the disturbance actuator's tau_d at its shaft.
        const double torque = d->is_joint ? c.sign * c.torque_constant_Nm_A * sample.iq_A
                                          : c.sign * sample.tau_d_Nm / c.gear_ratio;
        cia402::Tpdo1 t;
        t.statusword = cia402::statusword_of(d->state);
        t.position_counts = counts(angle, *d, flip);
        t.torque_permille = static_cast<std::int16_t>(
            std::clamp(std::nearbyint(1000.0 * torque / c.rated_torque_Nm), -32768.0, 32767.0));
        out.push_back(cia402::tpdo1(c.node_id, t));
        if (c.velocity_feedback) {
          out.push_back(cia402::tpdo2(
              c.node_id, static_cast<std::int32_t>(
                             std::llround(s * vel * c.gear_ratio / kTwoPi * c.counts_per_turn))));
        }
      } else {
        out.push_back(odrive::encoder_estimates(
            c.node_id, {static_cast<float>(s * angle * c.gear_ratio / kTwoPi),
                        static_cast<float>(s * vel * c.gear_ratio / kTwoPi)}));
        if (c.torque_feedback) {
          const double iq = d->is_joint
                                ? c.sign * sample.iq_A
                                : c.sign * sample.tau_d_Nm / c.gear_ratio / c.torque_constant_Nm_A;
          out.push_back(odrive::iq(c.node_id, {static_cast<float>(iq), static_cast<float>(iq)}));
        }
      }
    }
    if (!fl.drop_torque_sensor.load() && !cfg.torque_sensor.on_request) {
      out.push_back(encode_sensor(cfg.torque_sensor, torque_sensor_value()));
    }
    if (cfg.accelerometer && !cfg.accelerometer->on_request) {
      out.push_back(encode_sensor(*cfg.accelerometer, sample.a_l_rad_s2));
    }
  }

  // One period: sample, send the feedback, apply the commands, advance the plant.
  void period() {
    CanFaults& fl = owner->faults();
    if (SimRig* fresh = owner->pending_plant_.exchange(nullptr)) {
      // A run's plant, sampled from this period on: its initial state is the feedback of this
      // SYNC, as the simulated rig's first sample is the fresh plant's.
      plant.reset(fresh);
      (void)plant->read(sample);
      owner->plant_generation_.fetch_add(1);
      if (owner->event_)
        event("plant of a run from period " + std::to_string(owner->periods_.load()));
    }
    if (fl.joint_fault.load() && joint.cfg->codec == Codec::cia402) {
      joint.state = cia402::DriveState::fault;
    } else if (fl.joint_fault.load()) {
      joint.axis_error |= odrive::kErrorDrvFault;
      joint.axis = odrive::AxisState::idle;
    }
    PeriodFrames& frames = delayed[(delayed_head + delayed_count) % delayed.size()];
    frames.n = 0;
    feedback(frames);
    if (fl.reorder.load()) std::reverse(frames.begin(), frames.end());
    if (fl.corrupt.load()) {
      for (auto& f : frames) f.len = static_cast<std::uint8_t>(f.len > 0 ? f.len - 1 : 1);
    }
    ++delayed_count;
    const std::size_t delay =
        std::min<std::size_t>(fl.delay_periods.load(), CanFaults::kMaxDelayPeriods);
    while (delayed_count > delay) {
      if (!fl.drop_feedback.load()) {
        for (const auto& f : delayed[delayed_head]) send(f);
      }
      delayed_head = (delayed_head + 1) % delayed.size();
      --delayed_count;
    }
    // The commands the drives hold now act over the next period.
    const CanDeviceConfig& jc = *joint.cfg;
    const CanDeviceConfig& dc = *dist.cfg;
    Actuation a;
    a.iq_ref_A = jc.sign * joint.torque_Nm() / jc.torque_constant_Nm_A;
    a.tau_d_cmd_Nm = dc.sign * dist.torque_Nm() * dc.gear_ratio;
    owner->joint_enabled_.store(joint.enabled());
    owner->dist_enabled_.store(dist.enabled());
    owner->joint_torque_.store(joint.torque_Nm());
    (void)plant->write(a);
    (void)plant->read(sample);
    owner->periods_.fetch_add(1);
  }

  void event(const std::string& text) {
    if (owner->event_) owner->event_(text);
  }

  void stop_event(const Device& d, const char* what) {
    if (!owner->event_) return;
    char line[160];
    std::snprintf(line, sizeof line, "%s drive (node %u): %s received after period %llu",
                  d.is_joint ? "joint" : "disturbance", d.cfg->node_id, what,
                  static_cast<unsigned long long>(owner->periods_.load()));
    event(line);
  }

  void stop_drive(Device& d, bool timeout) {
    if (timeout) owner->hb_timeouts_.fetch_add(1);
    if (timeout && owner->event_) {  // the line only for a listener: a period allocates nothing
      const std::int64_t last =
          d.cfg->codec == Codec::cia402 ? master_heartbeat_ns : d.last_command_ns;
      char line[160];
      std::snprintf(line, sizeof line,
                    "%s drive (node %u) stopped: %s after %.1f ms of silence (timeout %.1f ms)",
                    d.is_joint ? "joint" : "disturbance", d.cfg->node_id,
                    d.cfg->codec == Codec::cia402 ? "heartbeat consumer timeout" : "watchdog",
                    (monotonic_ns() - last) / 1e6, d.cfg->heartbeat_timeout_s * 1e3);
      event(line);
    }
    if (d.cfg->codec == Codec::cia402) {
      if (d.state == cia402::DriveState::operation_enabled) d.state = cia402::DriveState::fault;
    } else {
      d.axis_error |= odrive::kErrorWatchdogTimerExpired;
      d.axis = odrive::AxisState::idle;
    }
  }

  void on_frame(const CanFrame& f) {
    if (f.can_id() == cia402::kNmtId && f.len == 2) {
      for (Device* d : {&joint, &dist}) {
        if (d->cfg->codec != Codec::cia402) continue;
        if (f.data[1] != 0 && f.data[1] != d->cfg->node_id) continue;
        switch (static_cast<cia402::NmtCommand>(f.data[0])) {
          case cia402::NmtCommand::start:
            d->nmt = cia402::NmtState::operational;
            break;
          case cia402::NmtCommand::stop:
            d->nmt = cia402::NmtState::stopped;
            break;
          default:
            d->nmt = cia402::NmtState::pre_operational;
            break;
        }
      }
      return;
    }
    if (f.can_id() == cia402::kSyncId && f.len == 0) {
      period();
      return;
    }
    if (cia402::decode_heartbeat(f, cfg.master_node_id)) {
      master_heartbeat_ns = monotonic_ns();
      master_heard = true;
      return;
    }
    if (f.rtr() && f.can_id() == cfg.torque_sensor.id && cfg.torque_sensor.on_request) {
      if (!owner->faults().drop_torque_sensor.load() && !owner->faults().drop_feedback.load()) {
        send(encode_sensor(cfg.torque_sensor, torque_sensor_value()));
      }
      return;
    }
    for (Device* d : {&joint, &dist}) {
      const CanDeviceConfig& c = *d->cfg;
      const std::uint8_t n = c.node_id;
      if (c.codec == Codec::cia402) {
        if (auto r = cia402::decode_rpdo1(f, n)) {
          if (d->nmt != cia402::NmtState::operational) return;
          const cia402::DriveState before = d->state;
          d->state = cia402::next_state(d->state, r->controlword, d->last_cw);
          if (r->controlword == cia402::kCwQuickStop &&
              before == cia402::DriveState::operation_enabled) {
            owner->stops_.fetch_add(1);
            stop_event(*d, "quick stop");
          }
          d->last_cw = r->controlword;
          d->target_permille = r->torque_permille;
          return;
        }
        if (auto toggle = cia402::decode_sdo_segment_request(f, n)) {
          if (upload_node != n || upload_pos >= upload_text.size()) {
            send(cia402::sdo_abort(n, 0, 0, 0x05040001));  // command specifier not valid
            return;
          }
          const std::size_t len = std::min<std::size_t>(7, upload_text.size() - upload_pos);
          const bool last = upload_pos + len >= upload_text.size();
          send(cia402::sdo_upload_segment(
              n, *toggle, reinterpret_cast<const std::uint8_t*>(upload_text.data() + upload_pos),
              static_cast<std::uint8_t>(len), last));
          upload_pos += len;
          if (last) upload_node = 0;
          return;
        }
        if (auto q = cia402::decode_sdo_request(f, n)) {
          if (q->download) {
            if (q->index == 0x1016 && q->subindex == 1) {
              d->consumer_ms = static_cast<std::uint16_t>(q->value & 0xFFFF);
            }
            if (q->index == 0x1017) d->producer_ms = static_cast<std::uint16_t>(q->value);
            send(cia402::sdo_download_ok(n, q->index, q->subindex));
          } else if (q->index == 0x1018) {
            // Identity: vendor, product, revision, serial (an emulator's own numbers).
            const std::uint32_t v[] = {4, 0x4A520000u, 0x402, 0x00010000u, 1000u + n};
            send(cia402::sdo_upload_reply(n, q->index, q->subindex,
                                          q->subindex < 5 ? v[q->subindex] : 0, 4));
          } else if (q->index == 0x1008 || q->index == 0x100A) {
            // Device name and software version: visible strings, longer than 4 bytes.
            upload_text = q->index == 0x1008 ? std::string("jointrig emulated CiA 402 drive")
                                             : std::string("emu-402 1.0.0");
            upload_pos = 0;
            upload_node = n;
            send(cia402::sdo_upload_segmented(n, q->index, q->subindex,
                                              static_cast<std::uint32_t>(upload_text.size())));
          } else if (q->index == 0x6076) {
            send(cia402::sdo_upload_reply(
                n, q->index, 0,
                static_cast<std::uint32_t>(std::llround(c.rated_torque_Nm * 1000.0)), 4));
          } else {
            send(cia402::sdo_abort(n, q->index, q->subindex, 0x06020000));  // no such object
          }
          return;
        }
      } else {
        if (odrive::node_of(f.can_id()) != n || f.extended()) continue;
        d->last_command_ns = monotonic_ns();  // any message to the axis feeds its watchdog
        if (auto t = odrive::decode_set_input_torque(f, n)) {
          d->target_Nm = *t;
          if (d->is_joint) period();
          return;
        }
        if (auto s = odrive::decode_set_axis_state(f, n)) {
          if (*s == odrive::AxisState::closed_loop_control && d->axis_error != 0) return;
          d->axis = *s;
          return;
        }
        switch (odrive::cmd_of(f.can_id())) {
          case odrive::Cmd::estop:
            if (d->axis == odrive::AxisState::closed_loop_control) {
              owner->stops_.fetch_add(1);
              stop_event(*d, "Estop");
            }
            d->axis_error |= odrive::kErrorEstopRequested;
            d->axis = odrive::AxisState::idle;
            return;
          case odrive::Cmd::clear_errors:
            if (!(d->is_joint && owner->faults().joint_fault.load())) d->axis_error = 0;
            return;
          case odrive::Cmd::get_version:
            if (f.rtr()) send(odrive::version(n, {2, 4, 4, 58, 0, 6, 10, 0}));
            return;
          default:
            return;
        }
      }
    }
  }

  void housekeeping() {
    const std::int64_t now = monotonic_ns();
    for (Device* d : {&joint, &dist}) {
      const CanDeviceConfig& c = *d->cfg;
      const auto hb_period_ns = static_cast<std::int64_t>(c.heartbeat_period_s * 1e9);
      if (c.codec == Codec::cia402) {
        if (d->consumer_ms != 0 && master_heard &&
            now - master_heartbeat_ns > static_cast<std::int64_t>(d->consumer_ms) * 1'000'000 &&
            d->state == cia402::DriveState::operation_enabled) {
          stop_drive(*d, true);
        }
        if (now - d->last_heartbeat_sent_ns >= hb_period_ns) {
          d->last_heartbeat_sent_ns = now;
          send(cia402::heartbeat(c.node_id, d->nmt));
        }
      } else {
        if (d->axis == odrive::AxisState::closed_loop_control &&
            now - d->last_command_ns > static_cast<std::int64_t>(c.heartbeat_timeout_s * 1e9)) {
          stop_drive(*d, true);
        }
        if (now - d->last_heartbeat_sent_ns >= hb_period_ns) {
          d->last_heartbeat_sent_ns = now;
          send(odrive::heartbeat(c.node_id, {d->axis_error, d->axis, 0, 0}));
        }
      }
      if (!d->enabled()) {
        if (d->is_joint)
          owner->joint_enabled_.store(false);
        else
          owner->dist_enabled_.store(false);
      }
    }
    CanFaults& fl = owner->faults();
    if (fl.bus_off.exchange(false)) {
      CanFrame e;
      e.id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
      e.len = CAN_ERR_DLC;
      send(e);
    }
  }

  void loop(const std::atomic<bool>& stop, bool exit_when_orphaned) {
    CanFrame f;
    bool told = false;
    while (!stop.load(std::memory_order_acquire)) {
      if (!bus->connected()) {
        if (!told) {
          event("the bus master is gone; the devices run on");
          told = true;
        }
        housekeeping();
        if (exit_when_orphaned && !joint.enabled() && !dist.enabled()) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      (void)bus->wait(monotonic_ns() + 2'000'000);
      if (owner->faults().frozen.load()) {
        while (bus->receive(f)) {
        }
        continue;
      }
      while (bus->receive(f)) on_frame(f);
      housekeeping();
    }
  }
};

SimConfig emulated_plant_config(SimConfig sim) {
  sim.command_delay_periods = 0;
  return sim;
}

CanEmulator::CanEmulator(const RigProfile& profile, std::unique_ptr<CanTransport> bus)
    : impl_(std::make_unique<Impl>(profile, std::move(bus))) {
  impl_->owner = this;
}

CanEmulator::~CanEmulator() {
  stop();
  delete pending_plant_.exchange(nullptr);
}

bool CanEmulator::hand_plant(SimRig* plant) noexcept {
  SimRig* expected = nullptr;
  return pending_plant_.compare_exchange_strong(expected, plant);
}

void CanEmulator::start(int fifo_priority) {
  stop_.store(false);
  std::atomic<bool> started{false};
  thread_ = std::thread([this, fifo_priority, &started] {
    ::pthread_setname_np(::pthread_self(), "can-emulator");
    if (fifo_priority > 0) {
      const sched_param p{std::clamp(fifo_priority, 1, 99)};
      const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p);
      fifo_priority_.store(rc == 0 ? p.sched_priority : -rc);
    }
    started.store(true, std::memory_order_release);
    impl_->loop(stop_, false);
  });
  while (!started.load(std::memory_order_acquire)) std::this_thread::yield();
}

void CanEmulator::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void CanEmulator::run(const std::atomic<bool>& stop_flag) {
  impl_->loop(stop_flag, true);
}

}  // namespace jointrig
