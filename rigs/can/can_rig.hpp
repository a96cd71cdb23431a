#pragma once
// The CAN rig: the joint's drive, the disturbance actuator's drive and the torque sensor (and
// optionally an accelerometer) on one CAN bus, as a profile's [can] section describes them
// (rigs/can/can_config.hpp), through a CanTransport (rigs/can/can_transport.hpp).
//
// One period on the bus, as the tick drives it (rt_core/core/rig.hpp: read() then write()):
//   write()  drains what came after the last read()'s deadline (counted late, discarded); sends
//            the commands (CiA 402 RPDO1, ODrive Set_Input_Torque: the disturbance drive first,
//            the joint last), the on-request sensors' remote frames, the daemon's heartbeat when
//            due, and SYNC last (CiA 402: the drives sample and apply at it);
//   read()   collects that SYNC's feedback (TPDOs, ODrive encoder estimates and Iq, the sensors)
//            that came during the sleep, and waits for what is still missing until
//            feedback_deadline_s after it was called, never longer. A complete set is a fresh
//            sample (sequence + 1, status ok); an incomplete one keeps the last complete sample
//            and sequence and returns stale, each missing frame counted: the supervisor trips
//            rig_lost after its stale_ticks. A drive in fault, an ODrive axis error, a lost
//            transport or bus-off returns fault (rig_fault).
// So a CiA 402 drive applies a command one period after the sample it was computed from: the
// one period of delay that issue 13's discrete analysis accounts for.
//
// configure(): NMT pre-operational, the start-up SDO writes (rigs/can/cia402.hpp), NMT start;
// ODrive: torque control, pass-through. activate(): clears faults, enables at zero torque and waits
// for operation enabled / closed loop. deactivate(): zero torque and a stop on the bus in the same
// tick: CiA 402 quick stop (the drive brakes and disables itself), ODrive Estop; the following
// idle ticks keep commanding zero and disabled. The drives stop by themselves when the daemon
// dies: CiA 402 heartbeat consumer (0x1016) on the daemon's heartbeat, ODrive watchdog on the
// per-period commands.
//
// read() and write() allocate, lock, log and throw nothing (tests/rigs/can/can_rig_test.cpp
// counts).

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "rigs/can/can_config.hpp"
#include "rigs/can/can_transport.hpp"
#include "rigs/can/cia402.hpp"
#include "rigs/can/odrive_can.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/core/rig.hpp"
#include "rt_core/loop/recording.hpp"

namespace jointrig {

/// The rig's health counters (read by other threads: relaxed atomics, written by the tick).
struct CanRigHealth {
  std::atomic<std::uint64_t> periods{0};
  std::atomic<std::uint64_t> complete_periods{0};
  std::atomic<std::uint64_t> missing_frames{0};  ///< expected feedback absent at the deadline
  std::atomic<std::uint64_t> late_frames{0};     ///< feedback that came after its deadline
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> frames_received{0};
  std::atomic<std::uint64_t> send_failures{0};
  std::atomic<std::uint64_t> error_frames{0};
  std::atomic<std::uint8_t> bus_state{0};  ///< CanBusState
  std::atomic<std::uint8_t> tx_error_counter{0};
  std::atomic<std::uint8_t> rx_error_counter{0};
  std::atomic<std::uint32_t> last_wait_ns{0};  ///< how long the last read() waited
  // The worst since CanRig::reset_bus_health_peaks() (the tick raises them, a reset lowers them).
  std::atomic<std::uint8_t> worst_bus_state{0};
  std::atomic<std::uint8_t> tx_error_counter_max{0};
  std::atomic<std::uint8_t> rx_error_counter_max{0};
};

class CanEmulator;

class CanRig final : public Rig, public ChannelSource {
 public:
  /// Opens the rig's end of the bus (at configure()).
  using Opener = std::function<std::unique_ptr<CanTransport>(CanRig&)>;
  /// Throws FieldError for a profile without [can]. Nothing is opened before configure().
  CanRig(const RigProfile& profile, Opener open);
  /// A rig on a transport already open (tests).
  CanRig(const RigProfile& profile, std::unique_ptr<CanTransport> transport);
  ~CanRig() override;

  [[nodiscard]] std::string_view name() const override { return "can"; }
  void configure() override;
  void activate() override;
  void deactivate() noexcept override;
  RigStatus read(Sensors& out) noexcept override;
  RigStatus write(const Actuation& command) noexcept override;
  [[nodiscard]] double period_s() const override { return period_s_; }
  [[nodiscard]] bool can_run_fast() const override { return false; }
  /// The bus's health, recorded with every run's samples (cumulative since configure()):
  /// can_frames_sent, can_frames_received, can_missing_frames, can_late_frames,
  /// can_error_frames, can_bus_state (0 error-active .. 3 bus-off), can_read_wait_us.
  [[nodiscard]] const ChannelSource* channels() const override { return this; }
  [[nodiscard]] std::span<const std::string_view> channel_names() const override;
  void sample_channels(std::span<double> out) const noexcept override;

  [[nodiscard]] const CanRigHealth& health() const noexcept { return health_; }
  [[nodiscard]] double bus_load() const noexcept { return bus_load_; }
  bool bus_health(RigBusHealth& out) const noexcept override;
  void reset_bus_health_peaks() noexcept override;
  [[nodiscard]] const CanConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] CanTransport& transport() noexcept { return *transport_; }
  /// What the last read() saw of each drive (for `rig check` and messages).
  [[nodiscard]] cia402::DriveState joint_state() const noexcept { return joint_.state; }
  [[nodiscard]] cia402::DriveState disturbance_state() const noexcept { return disturbance_.state; }
  /// The in-process emulators (kind "can-emulated"), kept alive as long as the rig. With them, a
  /// plan's rig settings ("environment.mode") configure the plant behind the devices, as on the
  /// simulated rig: prepare_run() builds a fresh plant, begin_run() hands it to the emulators.
  void attach(std::shared_ptr<CanEmulator> emulator);
  /// The in-process emulators, or null on a real bus.
  [[nodiscard]] CanEmulator* emulator() const noexcept { return emulator_.get(); }

  // --- Bring-up (`jointrig rig check`): off the loop only, with the rig to itself (before the
  // loop runs, or while it is parked). Each waits by running bus periods at zero torque (the
  // drives stay fed: heartbeat, SYNC, commands; enabled if the rig is active). ---
  /// The answer to one SDO upload (an object read) from a CiA 402 node.
  struct SdoRead {
    enum class Kind : std::uint8_t { value, text, abort, timeout } kind = Kind::timeout;
    std::uint32_t value = 0;  ///< value: the object; abort: the abort code
    std::string text;         ///< text: a segmented upload's bytes (a visible string)
  };
  /// Reads object index:subindex of CiA 402 node `node`, expedited or segmented, waiting at most
  /// `timeout_s` for each answer.
  SdoRead sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t subindex, double timeout_s);
  /// Asks ODrive node `node` for its Get_Version message (a remote frame); nothing when it does
  /// not answer within `timeout_s`.
  std::optional<odrive::Version> odrive_version(std::uint8_t node, double timeout_s);
  /// Runs bus periods at zero torque for `seconds`.
  void idle_for(double seconds);
  /// The heartbeats received from a drive (any thread: relaxed atomics, written by read()).
  struct HeartbeatCount {
    std::uint64_t count = 0;
    std::int64_t last_ns = 0;  ///< monotonic time of the last one
  };
  [[nodiscard]] HeartbeatCount heartbeats(bool joint) const noexcept;
  [[nodiscard]] std::unique_ptr<RigRunState> prepare_run(
      std::span<const RigSetting> settings) const override;
  void begin_run(std::unique_ptr<RigRunState>& state) noexcept override;

 private:
  struct Drive {
    const CanDeviceConfig* cfg = nullptr;
    bool is_joint = false;
    cia402::DriveState state = cia402::DriveState::not_ready_to_switch_on;
    std::uint16_t last_cw = 0;
    std::uint32_t odrive_error = 0;
    std::uint8_t odrive_state = 0;
    bool heartbeat_seen = false;
    std::atomic<std::uint64_t> heartbeats{0};
    std::atomic<std::int64_t> last_heartbeat_ns{0};
    // The period's raw feedback.
    double angle_rad = 0.0, velocity_rad_s = 0.0, torque_or_current = 0.0;
  };
  void dispatch(const CanFrame& f) noexcept;
  void send(const CanFrame& f) noexcept;
  void send_commands(double iq_ref_A, double tau_d_Nm, bool enabled) noexcept;
  void publish_health() noexcept;
  void sdo_write(const CanDeviceConfig& d, const cia402::SdoWrite& w);
  /// Runs bus periods (commands at zero, SYNC, read) off the loop until `done` or timeout.
  template <typename Done>
  bool cycle_until(double timeout_s, bool enable, Done done);

  CanConfig cfg_;
  Opener open_;
  double period_s_;
  double bus_load_;
  std::unique_ptr<CanTransport> transport_;
  std::shared_ptr<CanEmulator> emulator_;
  SimConfig sim_;  // the profile's [sim]: the emulated plant's base
  Drive joint_;
  Drive disturbance_;
  bool any_cia402_ = false;
  bool active_ = false;
  bool stop_sent_ = false;
  bool enabling_ = false;       // activate(): walk the state machine toward operation enabled
  std::uint32_t expected_ = 0;  // feedback bits of one period
  std::uint32_t got_ = 0;
  double tau_s_Nm_ = 0.0;
  double a_l_ = 0.0;
  double prev_theta_l_ = 0.0;
  bool have_prev_theta_l_ = false;
  std::uint64_t plant_generation_ = 0;  // the emulator's, at the last complete read()
  Sensors last_;
  std::uint64_t tick_ = 0;
  std::uint64_t heartbeat_every_ = 1;
  CanRigHealth health_;
  // bring-up: the next frame with this id is kept for sdo_read() / odrive_version()
  bool capture_armed_ = false;
  std::uint32_t capture_id_ = 0;
  bool captured_ = false;
  CanFrame capture_;
  template <typename Request>
  std::optional<CanFrame> exchange(std::uint32_t reply_id, double timeout_s, Request send_request);
};

/// The rig of kind "can": the bus of the profile's can.interface; an interface "unix:PATH" is
/// the named SeqPacket socket of `jointrig emulate --socket PATH`.
std::unique_ptr<Rig> make_can_rig(const RigProfile& profile);
/// The rig of kind "can-emulated": the CAN rig over a socket pair, with the device emulators of
/// rigs/can/can_emulator.hpp on the other end, in this process; their thread runs at SCHED_FIFO
/// `emulator_priority` where permitted (CanEmulator::start()), 0: normal priority.
std::unique_ptr<Rig> make_emulated_can_rig(const RigProfile& profile, int emulator_priority = 0);

}  // namespace jointrig
