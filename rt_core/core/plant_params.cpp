#include "rt_core/core/plant_params.hpp"

#include <cmath>
#include <stdexcept>

#include "rt_core/core/field_error.hpp"

namespace jointrig {

void PlantParams::validate() const {
  const struct {
    const char* name;
    double value;
  } fields[] = {{"Kt_Nm_A", Kt_Nm_A},
                {"Jm_kgm2", Jm_kgm2},
                {"Jl_kgm2", Jl_kgm2},
                {"Ks_Nm_rad", Ks_Nm_rad},
                {"Rg", Rg},
                {"Ke_Nm_rad", Ke_Nm_rad},
                {"g_trq_rad_s", g_trq_rad_s},
                {"g_acc_rad_s", g_acc_rad_s}};
  for (const auto& f : fields) {
    if (!std::isfinite(f.value) || f.value <= 0.0) {
      throw FieldError(std::string("plant.") + f.name,
                       std::string("plant.") + f.name + " must be positive and finite");
    }
  }
  if (!std::isfinite(Dm_Nms_rad) || Dm_Nms_rad < 0.0) {
    throw FieldError("plant.Dm_Nms_rad", "plant.Dm_Nms_rad must be non-negative and finite");
  }
}

double PlantParams::omega_a() const {
  return std::sqrt(Ks_Nm_rad / Jl_kgm2);
}
double PlantParams::omega_r() const {
  return std::sqrt(Ks_Nm_rad / (Jm_kgm2 * Rg * Rg) + Ks_Nm_rad / Jl_kgm2);
}
double PlantParams::omega_ae() const {
  return std::sqrt(Ke_Nm_rad / Jl_kgm2);
}
double PlantParams::omega_ar() const {
  return std::sqrt((Ke_Nm_rad + Ks_Nm_rad) / Jl_kgm2);
}

}  // namespace jointrig
