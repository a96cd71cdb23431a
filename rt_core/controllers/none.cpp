#include "rt_core/controllers/controllers.hpp"

namespace jointrig {

BuiltController build_none(const ControllerSpec& spec, const PlantParams& /*plant*/) {
  OptionReader(spec).finish();
  Diagram d = controller_skeleton();
  d.gain("iq_ref_A", 1.0, "ref");
  return {std::move(d), {"none", "i_q^ref [A]", {}, {}}};
}

}  // namespace jointrig
