#pragma once
// Steps a real Controller (its tick code, Controller::step) against the ZOH-discretised linear
// plant of rt_core/linear/plant_model.hpp: the "ideal linear plant" of the closed-loop tests.

#include <functional>
#include <vector>

#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/plant_model.hpp"

namespace jointrig::test {

struct LoopTrace {
  std::vector<double> t_s;
  /// One row per sample, the plant outputs in kPlantOutputs order, read before the tick's write.
  std::vector<std::array<double, kPlantOutputs.size()>> y;
  std::vector<double> iq_ref_A;

  [[nodiscard]] std::vector<double> channel(std::string_view name) const;
};

/// Runs `samples` ticks. ref(t) and tau_ext(t) give the controller reference and the external
/// torque input of the plant at tick time t.
LoopTrace simulate_loop(Controller& controller, const StateSpace& continuous_plant,
                        const std::function<double(double)>& ref,
                        const std::function<double(double)>& tau_ext, int samples);

/// Normalised root-mean-square error: RMS(a - b) / (max(b) - min(b)).
double nrmse(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace jointrig::test
