#include "rt_core/linear/plant_model.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

StateSpace two_inertia_model(const PlantParams& p, const PlantModelOptions& o) {
  p.validate();
  require_non_negative("plant_model.Ke_Nm_rad", o.Ke_Nm_rad);
  require_non_negative("plant_model.De_Nms_rad", o.De_Nms_rad);
  require_non_negative("plant_model.Ds_Nms_rad", o.Ds_Nms_rad);
  require_non_negative("plant_model.current_bandwidth_rad_s", o.current_bandwidth_rad_s);

  // State order: theta_m, omega_m, theta_l, omega_l, then the optional lags.
  enum : int { kThm, kWm, kThl, kWl };
  int n = 4;
  const int kIq = o.current_bandwidth_rad_s > 0.0 ? n++ : -1;
  const int kTrq = o.torque_sensor_lag ? n++ : -1;
  const int kAcc = o.accelerometer_lag ? n++ : -1;
  // Every signal is a row over [x; i_q^ref; tau_ext_in].
  using Row = Eigen::RowVectorXd;
  const int uq = n;
  const int ue = n + 1;
  auto zero = [&] { return Row::Zero(n + 2); };

  Row iq = zero();
  if (kIq >= 0) {
    iq(kIq) = 1.0;
  } else {
    iq(uq) = 1.0;
  }
  Row tau_s = zero();
  tau_s(kThm) = p.Ks_Nm_rad / p.Rg;
  tau_s(kThl) = -p.Ks_Nm_rad;
  tau_s(kWm) += o.Ds_Nms_rad / p.Rg;
  tau_s(kWl) += -o.Ds_Nms_rad;
  Row tau_ext = zero();
  tau_ext(kThl) = o.Ke_Nm_rad;
  tau_ext(kWl) = o.De_Nms_rad;
  tau_ext(ue) = 1.0;
  const Row a_m =
      (p.Kt_Nm_A * iq - tau_s / p.Rg - p.Dm_Nms_rad * Row::Unit(n + 2, kWm)) / p.Jm_kgm2;
  const Row a_l = (tau_s - tau_ext) / p.Jl_kgm2;

  Eigen::MatrixXd ab = Eigen::MatrixXd::Zero(n, n + 2);
  ab(kThm, kWm) = 1.0;
  ab.row(kWm) = a_m;
  ab(kThl, kWl) = 1.0;
  ab.row(kWl) = a_l;
  if (kIq >= 0) {
    ab(kIq, kIq) = -o.current_bandwidth_rad_s;
    ab(kIq, uq) = o.current_bandwidth_rad_s;
  }
  Row tau_s_meas = tau_s;
  if (kTrq >= 0) {
    ab.row(kTrq) = p.g_trq_rad_s * (tau_s - Row::Unit(n + 2, kTrq));
    tau_s_meas = Row::Unit(n + 2, kTrq);
  }
  Row a_l_meas = a_l;
  if (kAcc >= 0) {
    ab.row(kAcc) = p.g_acc_rad_s * (a_l - Row::Unit(n + 2, kAcc));
    a_l_meas = Row::Unit(n + 2, kAcc);
  }
  const Row outputs[] = {Row::Unit(n + 2, kThm),
                         Row::Unit(n + 2, kWm),
                         iq,
                         tau_s_meas,
                         a_l_meas,
                         Row::Unit(n + 2, kThl),
                         Row::Unit(n + 2, kWl),
                         a_m,
                         tau_ext,
                         tau_s,
                         a_l};
  static_assert(std::size(outputs) == kPlantOutputs.size());
  Eigen::MatrixXd cd(static_cast<Eigen::Index>(kPlantOutputs.size()), n + 2);
  for (std::size_t i = 0; i < kPlantOutputs.size(); ++i) {
    cd.row(static_cast<Eigen::Index>(i)) = outputs[i];
  }
  return {ab.leftCols(n), ab.rightCols(2), cd.leftCols(n), cd.rightCols(2)};
}

}  // namespace jointrig
