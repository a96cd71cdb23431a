#pragma once
// The simulated rig that a loop owns for its whole life (rigs/rig_factory.hpp makes it for
// `--rig sim`). Each run gets a fresh SimRig (rigs/sim/sim_rig.hpp), built and activated off the
// loop from the profile's [sim] table with the plan's settings and seed (prepare_run()), and
// swapped in at the run's first tick (begin_run()); the plant it replaces goes back with the run
// for destruction. Between runs the last plant goes on under the loop's zero command, so a run's
// samples depend only on its plan and seed, never on what ran before it.

#include <memory>
#include <span>
#include <string_view>

#include "rigs/sim/sim_config.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "rt_core/core/rig.hpp"
#include "rt_core/loop/recording.hpp"

namespace jointrig {

class SimBench final : public Rig, public ChannelSource {
 public:
  /// `base`: the profile's [sim] table. Throws std::invalid_argument naming the bad field.
  SimBench(SimConfig base, double period_s);

  [[nodiscard]] std::string_view name() const override { return "sim"; }
  void configure() override;
  void activate() override;
  void deactivate() noexcept override;
  RigStatus read(Sensors& out) noexcept override;
  RigStatus write(const Actuation& command) noexcept override;
  [[nodiscard]] double period_s() const override { return period_s_; }
  [[nodiscard]] bool can_run_fast() const override { return true; }
  [[nodiscard]] const ChannelSource* channels() const override { return this; }

  /// The profile's [sim] table with `settings` (its keys, prefixed "rig." in errors) applied.
  [[nodiscard]] SimConfig config_for(std::span<const RigSetting> settings) const;
  [[nodiscard]] std::unique_ptr<RigRunState> prepare_run(
      std::span<const RigSetting> settings) const override;
  void begin_run(std::unique_ptr<RigRunState>& state) noexcept override;

  [[nodiscard]] std::span<const std::string_view> channel_names() const override;
  void sample_channels(std::span<double> out) const noexcept override;

  /// The plant of the run in progress (or of the last one).
  [[nodiscard]] const SimRig& plant() const { return *current_; }

 private:
  SimConfig base_;
  double period_s_;
  std::unique_ptr<SimRig> current_;
};

}  // namespace jointrig
