#pragma once
// The bidirectional drivability matrix (2.7) of a controlled joint,
//
//   [a_l]   [G_bf  G_f ] [tau_l^ext]
//   [a_m] = [G_b   G_fb] [tau_m    ],
//
// G_bf = a_l / tau_l^ext (back-forward), G_b = a_m / tau_l^ext (back), G_f = a_l / tau_m
// (forward), G_fb = a_m / tau_m (forward-back), read from a joint loop (joint_loop.hpp):
// tau_l^ext is its input "tau_ext_in_Nm" (with a free load, K_e = 0, this is the whole external
// torque), tau_m its input "tau_m_Nm" (a motor torque added at the plant's current input, unseen
// by the controller), a_l and a_m the plant's true accelerations. The controller's reference is
// held at zero.
//
// The ideal (2.8) is |G_bf| = 1/J_ln, |G_b| = R_g/J_ln, |G_f| = 1/(J_mn R_g), |G_fb| = 1/J_mn.
// With the sign convention of rt_core/core/types.hpp (tau_l^ext opposes positive load motion) the
// ideal G_bf and G_b are negative: -1/J_ln and -R_g/J_ln.

#include "rt_core/core/plant_params.hpp"
#include "rt_core/linear/diagram.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig::analysis {

struct DrivabilityMatrix {
  StateSpace G_bf;  ///< a_l / tau_l^ext [1/(kg m^2)]
  StateSpace G_b;   ///< a_m / tau_l^ext
  StateSpace G_f;   ///< a_l / tau_m
  StateSpace G_fb;  ///< a_m / tau_m
};

struct IdealDrivability {
  double G_bf = 0.0, G_b = 0.0, G_f = 0.0, G_fb = 0.0;  ///< (2.8), signed as above
};

/// The four functions of (2.7) from a joint loop, continuous (period_s == 0) or at period_s.
DrivabilityMatrix drivability_matrix(const Diagram& joint_loop, double period_s = 0.0);

/// (2.8) from the nominal parameters.
IdealDrivability ideal_drivability(const PlantParams& nominal);

}  // namespace jointrig::analysis
