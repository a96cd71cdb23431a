#include "rigs/sim/sim_bench.hpp"

#include <utility>

namespace jointrig {

namespace {

class SimRunState final : public RigRunState {
 public:
  explicit SimRunState(std::unique_ptr<SimRig> rig) : rig_(std::move(rig)) {}
  [[nodiscard]] std::uint64_t seed() const override { return rig_->config().seed; }
  std::unique_ptr<SimRig>& rig() noexcept { return rig_; }

 private:
  std::unique_ptr<SimRig> rig_;
};

}  // namespace

SimBench::SimBench(SimConfig base, double period_s)
    : base_(base), period_s_(period_s), current_(std::make_unique<SimRig>(base_, period_s_)) {}

void SimBench::configure() {
  current_->configure();
}
void SimBench::activate() {
  current_->activate();
}
void SimBench::deactivate() noexcept {
  current_->deactivate();
}
RigStatus SimBench::read(Sensors& out) noexcept {
  return current_->read(out);
}
RigStatus SimBench::write(const Actuation& command) noexcept {
  return current_->write(command);
}

SimConfig SimBench::config_for(std::span<const RigSetting> settings) const {
  return with_settings(base_, settings);
}

std::unique_ptr<RigRunState> SimBench::prepare_run(std::span<const RigSetting> settings) const {
  auto rig = std::make_unique<SimRig>(config_for(settings), period_s_);
  rig->configure();
  rig->activate();
  return std::make_unique<SimRunState>(std::move(rig));
}

void SimBench::begin_run(std::unique_ptr<RigRunState>& state) noexcept {
  if (state == nullptr) return;
  // Only this rig's prepare_run() makes the states it is given.
  std::swap(current_, static_cast<SimRunState&>(*state).rig());
}

std::span<const std::string_view> SimBench::channel_names() const {
  return SimRig::truth_channel_names();  // not current_'s: other threads ask, the loop swaps it
}

void SimBench::sample_channels(std::span<double> out) const noexcept {
  current_->sample_channels(out);
}

}  // namespace jointrig
