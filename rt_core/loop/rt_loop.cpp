#include "rt_core/loop/rt_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace jointrig {

std::vector<std::string> recording_channels(const ChannelSource* extra) {
  std::vector<std::string> names(kTickChannels.begin(), kTickChannels.end());
  if (extra != nullptr) {
    for (const auto n : extra->channel_names()) names.emplace_back(n);
  }
  return names;
}

RtLoop::RtLoop(Rig& rig, Supervisor& supervisor, TickSink* sink, bool fast)
    : rig_(rig), supervisor_(supervisor), sink_(sink), extra_(rig.channels()), fast_(fast) {
  if (fast && !rig.can_run_fast()) {
    throw std::invalid_argument("rt.pace: the " + std::string(rig.name()) +
                                " rig runs in real time only");
  }
  row_size_ = kTickChannels.size() + (extra_ != nullptr ? extra_->channel_names().size() : 0);
  if (row_size_ > row_.size()) {
    throw std::invalid_argument("the " + std::string(rig.name()) + " rig records " +
                                std::to_string(row_size_) + " channels, more than the " +
                                std::to_string(row_.size()) + " a tick can carry");
  }
  const SupervisorParams& p = supervisor.params();
  end_ramp_ticks_ = std::max<std::uint32_t>(
      1, static_cast<std::uint32_t>(std::ceil(p.ramp_time_s / p.period_s - 1e-9)));
}

bool RtLoop::submit(PreparedRun* run) noexcept {
  if (run == nullptr || inbox_.write_available() == 0) return false;
  run->outcome = {};
  return inbox_.push(run);
}

PreparedRun* RtLoop::take_finished() noexcept {
  PreparedRun* run = nullptr;
  return outbox_.pop(run) ? run : nullptr;
}

bool RtLoop::park(double timeout_s) {
  park_requested_.store(true, std::memory_order_release);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (state() != State::parked) {
    if (std::chrono::steady_clock::now() > until) {
      park_requested_.store(false, std::memory_order_release);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

void RtLoop::rearm() noexcept {
  rearm_requested_.store(true, std::memory_order_release);
  park_requested_.store(false, std::memory_order_release);
}

void RtLoop::unpark() noexcept {
  park_requested_.store(false, std::memory_order_release);
}

void RtLoop::start_parked() noexcept {
  park_requested_.store(true, std::memory_order_release);
  parked_ = true;  // no tick has run: the thread that will run them starts after this
  state_.store(State::parked, std::memory_order_release);
}

TickNext RtLoop::operator()(const TickInfo& info) noexcept {
  if (stop_.load(std::memory_order_acquire)) return TickNext::stop;
  return tick(info.wake_ns);
}

void RtLoop::begin(PreparedRun& run) noexcept {
  run_ = &run;
  k_ = 0;
  ramp_left_ = 0;
  rig_.begin_run(run.rig_state);  // run.rig_state now holds what the rig replaced
  supervisor_.begin_run(run.instability_trip);
  run_k_.store(0, std::memory_order_relaxed);
  state_.store(State::running, std::memory_order_release);
}

void RtLoop::finish(LoopOutcome::End end) noexcept {
  PreparedRun& run = *run_;
  run.outcome.end = end;
  run.outcome.ticks = k_;
  if (end == LoopOutcome::End::tripped) run.outcome.trip = supervisor_.trip();
  supervisor_.end_run();
  // The end-of-run guard: the next ticks ramp the last command to zero.
  ramp_from_ = last_command_;
  ramp_left_ = end_ramp_ticks_;
  run_ = nullptr;
  (void)outbox_.push(&run);  // at most one run is out at a time: there is room
  state_.store(supervisor_.tripped() ? State::tripped : State::idle, std::memory_order_release);
}

Actuation RtLoop::idle_command() noexcept {
  if (ramp_left_ == 0) return {};
  --ramp_left_;
  const double remaining = static_cast<double>(ramp_left_) / static_cast<double>(end_ramp_ticks_);
  return {ramp_from_.iq_ref_A * remaining, ramp_from_.tau_d_cmd_Nm * remaining};
}

TickNext RtLoop::tick(std::int64_t now_ns) noexcept {
  ticks_.store(ticks_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);

  // Parking and re-arming (an operator's reset), between runs only.
  if (run_ == nullptr) {
    if (rearm_requested_.exchange(false, std::memory_order_acq_rel)) {
      supervisor_.reset();
      rig_active_ = true;
      parked_ = false;
      state_.store(State::idle, std::memory_order_release);
    } else if (park_requested_.load(std::memory_order_acquire)) {
      parked_ = true;
      state_.store(State::parked, std::memory_order_release);
    } else if (parked_) {
      parked_ = false;  // unparked without a reset
      state_.store(supervisor_.tripped() ? State::tripped : State::idle, std::memory_order_release);
    }
  }

  if (run_ == nullptr) {
    PreparedRun* next = nullptr;
    if (inbox_.pop(next)) {
      if (parked_ || supervisor_.tripped() || !rig_active_) {
        // A run never starts on a tripped rig: it ends before its first tick.
        next->outcome.end = LoopOutcome::End::tripped;
        next->outcome.ticks = 0;
        next->outcome.trip = supervisor_.trip();
        (void)outbox_.push(next);
      } else {
        begin(*next);
      }
    }
  }
  if (parked_) return TickNext::wait;

  PreparedRun* run = run_;
  if (run != nullptr && fast_ && sink_ != nullptr) sink_->wait_for_room(run->abort);
  if (run != nullptr && run->abort.load(std::memory_order_acquire)) {
    finish(LoopOutcome::End::aborted);
    run = nullptr;  // this tick is an idle one, ramping to zero
  }

  const RigStatus read_status = rig_.read(sensors_);
  const std::uint64_t index = run != nullptr ? run->first_sample + k_ : ticks();
  const bool ok = supervisor_.check(sensors_, read_status, now_ns, index);

  TickSample& x = sample_;
  x.tick = index;
  x.sensors = sensors_;
  Actuation command;
  if (run != nullptr) {
    const double t = static_cast<double>(k_) * rig_.period_s();
    x.t_s = t;
    x.reference = run->signals.reference(t);
    x.excitation_A = run->signals.current_excitation_A(t);
    if (ok) {
      // The controller applies the supervisor's current limit itself, so that its observers
      // see the current that is applied and its integrators do not wind up.
      const CommandLimit limit{x.excitation_A, supervisor_.params().limits.current_A};
      command.iq_ref_A = run->controller->step(sensors_, x.reference, limit);
      command.tau_d_cmd_Nm = run->signals.disturbance_Nm(t);
    }
  } else {
    x.t_s = 0.0;
    x.reference = 0.0;
    x.excitation_A = 0.0;
    command = idle_command();
  }
  command = supervisor_.limit(command);
  x.command = command;
  last_command_ = command;

  const RigStatus write_status = rig_.write(command);
  if (write_status == RigStatus::fault || write_status == RigStatus::not_active) {
    if (rig_active_) supervisor_.write_failed(write_status);
  }

  if (run != nullptr) {
    const Sensors& s = x.sensors;
    const double values[kTickChannels.size()] = {
        x.t_s,         x.reference,     x.excitation_A, command.iq_ref_A, command.tau_d_cmd_Nm,
        s.theta_m_rad, s.omega_m_rad_s, s.iq_A,         s.tau_s_Nm,       s.a_l_rad_s2,
        s.theta_l_rad, s.omega_l_rad_s, s.tau_d_Nm};
    std::copy(std::begin(values), std::end(values), row_.begin());
    const std::span<double> row(row_.data(), row_size_);
    if (extra_ != nullptr) extra_->sample_channels(row.subspan(kTickChannels.size()));
    if (run->recording != nullptr) (void)run->recording->push(row);
    if (sink_ != nullptr && !sink_->emit(x, row, run)) ++run->outcome.lost_samples;
    ++k_;
    run_k_.store(k_, std::memory_order_relaxed);
    if (supervisor_.tripped()) {
      finish(LoopOutcome::End::tripped);
    } else if (k_ >= run->ticks) {
      finish(LoopOutcome::End::completed);
    }
  } else {
    if (sink_ != nullptr) (void)sink_->emit(x, {}, nullptr);
    if (supervisor_.tripped()) {
      state_.store(State::tripped, std::memory_order_release);
      if (rig_active_ && supervisor_.ramp_done()) {
        rig_.deactivate();
        rig_active_ = false;
        deactivations_.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
  return run_ != nullptr ? TickNext::go : TickNext::wait;
}

LoopOutcome run_offline(RtLoop& loop, PreparedRun& run) noexcept {
  if (!loop.submit(&run)) {
    LoopOutcome refused;
    refused.end = LoopOutcome::End::rig_fault;
    return refused;
  }
  const double ts = loop.rig().period_s();
  std::uint64_t k = 0;
  for (;;) {
    const auto now_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * ts * 1e9));
    (void)loop.tick(now_ns);
    ++k;
    if (PreparedRun* done = loop.take_finished(); done != nullptr) return done->outcome;
  }
}

}  // namespace jointrig
