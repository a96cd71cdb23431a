#pragma once
// Device emulators for the CAN rig: a CiA 402 drive, an ODrive and a CAN sensor per the profile's
// [can] section, answering frames the way those devices do (NMT, SDO, the CiA 402 state machine,
// PDOs on SYNC, heartbeats and heartbeat-consumer timeout; CANSimple commands, cyclic encoder
// estimates and Iq, watchdog, Estop), with the profile's simulated plant (rigs/sim/sim_rig.hpp)
// behind them, stepped once per period on a virtual clock: at each SYNC (CiA 402), or at the
// joint ODrive's Set_Input_Torque (CANSimple has no SYNC), the devices sample the plant, send
// their feedback, then apply the commands they last received and the plant advances one period.
// Heartbeat consumption and production run on the wall clock, as on real devices.
//
// Fault injection (any thread): drop or delay the feedback, corrupt it, reorder it, put the bus
// off, raise a drive's fault bit, flip an encoder's or the torque sensor's sign.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "rigs/can/can_transport.hpp"
#include "rigs/profile/profile.hpp"
#include "rigs/sim/sim_rig.hpp"

namespace jointrig {

struct CanFaults {
  std::atomic<bool> drop_feedback{false};       ///< no feedback frames at all
  std::atomic<bool> drop_torque_sensor{false};  ///< the torque sensor falls silent
  static constexpr std::uint32_t kMaxDelayPeriods = 63;
  std::atomic<std::uint32_t> delay_periods{0};  ///< feedback sent this many periods late (<= 63)
  std::atomic<bool> corrupt{false};             ///< feedback with a wrong length (undecodable)
  std::atomic<bool> reorder{false};             ///< feedback frames in reverse order
  std::atomic<bool> bus_off{false};             ///< send an error frame: controller bus-off
  std::atomic<bool> joint_fault{false};         ///< the joint drive faults (statusword bit 3)
  std::atomic<bool> flip_joint_encoder{false};  ///< the joint encoder counts the other way
  std::atomic<bool> flip_load_encoder{false};   ///< the disturbance drive's (load) encoder too
  std::atomic<bool> flip_torque_sensor{false};  ///< the torque sensor reports -tau_s
  std::atomic<bool> frozen{false};              ///< the emulator ignores everything (a dead node)
};

class CanEmulator {
 public:
  /// The emulated devices of `profile` on `bus` (the devices' end).
  CanEmulator(const RigProfile& profile, std::unique_ptr<CanTransport> bus);
  ~CanEmulator();
  CanEmulator(const CanEmulator&) = delete;
  CanEmulator& operator=(const CanEmulator&) = delete;

  /// Runs the devices on a thread of their own until stop() or destruction. `fifo_priority`
  /// 1..99: the thread runs at that SCHED_FIFO priority where permitted (below the loop's, so that
  /// the devices answer a SYNC within the period however loaded the machine; it sleeps in the
  /// bus's wait between frames), else at normal priority (fifo_priority() says which); 0: normal.
  void start(int fifo_priority = 0);
  /// The SCHED_FIFO priority the emulator's thread got, 0 at normal priority, -errno when the
  /// requested one was refused. Valid once the thread runs (start() waits for it).
  [[nodiscard]] int fifo_priority() const noexcept { return fifo_priority_.load(); }
  void stop();
  /// Runs on the calling thread until `stop_flag` is set, or until the peer has gone and every
  /// drive has stopped (`jointrig emulate`): a bus whose master died keeps its devices running
  /// until their heartbeat consumer or watchdog stops them.
  void run(const std::atomic<bool>& stop_flag);
  /// Called on the emulator's thread for every event worth a line ("joint drive stopped:
  /// heartbeat timeout after 52.1 ms of silence"). Set before start()/run().
  void on_event(std::function<void(const std::string&)> f) { event_ = std::move(f); }

  CanFaults& faults() noexcept { return faults_; }
  /// Any thread: the plant to put behind the devices at the next period (a run's fresh plant,
  /// configured and activated). Takes ownership and returns true, unless another plant is still
  /// waiting (false: the caller keeps it). Lock-free, allocation-free.
  bool hand_plant(SimRig* plant) noexcept;
  /// Plants handed over and put behind the devices so far (hand_plant()); incremented before
  /// the first feedback sampled from the new plant is sent.
  [[nodiscard]] std::uint64_t plant_generation() const noexcept { return plant_generation_.load(); }
  /// Periods the plant has advanced.
  [[nodiscard]] std::uint64_t periods() const noexcept { return periods_.load(); }
  /// Whether each drive is producing torque (enabled and not stopped).
  [[nodiscard]] bool joint_enabled() const noexcept { return joint_enabled_.load(); }
  [[nodiscard]] bool disturbance_enabled() const noexcept { return dist_enabled_.load(); }
  /// The last commanded joint torque the joint drive applies [N m, drive direction].
  [[nodiscard]] double joint_torque_Nm() const noexcept { return joint_torque_.load(); }
  /// Quick stops / Estops the drives received.
  [[nodiscard]] std::uint64_t stops_received() const noexcept { return stops_.load(); }
  /// Heartbeat-consumer or watchdog timeouts that stopped a drive.
  [[nodiscard]] std::uint64_t heartbeat_timeouts() const noexcept { return hb_timeouts_.load(); }

  struct Impl;

 private:
  std::function<void(const std::string&)> event_;
  std::unique_ptr<Impl> impl_;
  CanFaults faults_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> periods_{0};
  std::atomic<bool> joint_enabled_{false};
  std::atomic<bool> dist_enabled_{false};
  std::atomic<double> joint_torque_{0.0};
  std::atomic<std::uint64_t> stops_{0};
  std::atomic<std::uint64_t> hb_timeouts_{0};
  std::atomic<SimRig*> pending_plant_{nullptr};
  std::atomic<std::uint64_t> plant_generation_{0};
  std::atomic<int> fifo_priority_{0};
};

/// The plant behind the emulated devices: the profile's [sim] without its command delay. The
/// bus itself delays every command by one period (a drive applies at the next SYNC, an ODrive at
/// the next period's Set_Input_Torque), which is what the profile's [rig] delay_periods
/// describes; the simulated rig's command FIFO models that same delay for `--rig sim`, so
/// keeping it here too would delay the emulated rig's commands twice.
SimConfig emulated_plant_config(SimConfig sim);

}  // namespace jointrig
