#pragma once
// Rewrites of a Diagram for analysis, without touching the diagram the tick runs:
//  - open_loop(): the loop transfer function at a named signal. Every consumer of the signal
//    reads a new external input instead ("<signal>@cut"), the producer's signal is read as an
//    output, and L = -(signal / cut input). With the convention of the controllers (the feedback
//    entering an outer integral path's error sum is the signal "loop_feedback", used only
//    there), cutting "ctrl.loop_feedback" gives the dissertation's open loop G_op with
//    G_cl = G_op / (1 + G_op), e.g. (2.52) and (4.25).
//  - add_input(): adds weight * (a new external input) to a signal, as seen by all its consumers
//    (e.g. a motor torque injected at the plant's current input for the drivability matrix).

#include <string>

#include "rt_core/linear/diagram.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig::analysis {

/// A copy of `d` in which every block input reading `signal` reads `replacement` instead (the
/// diagram's outputs still read `signal`). `replacement` must be defined by the caller after.
Diagram reroute(const Diagram& d, const std::string& signal, const std::string& replacement);

/// The SISO loop transfer function L at `signal` (continuous if period_s == 0, else every block
/// ZOH-discretised at period_s): the loop is cut at the signal's consumers and
/// L = -(signal / injected), so that a unity negative feedback loop closed there has
/// complementary sensitivity L / (1 + L). Throws std::invalid_argument if `signal` is not
/// produced by a block or is consumed by none.
StateSpace open_loop(const Diagram& d, const std::string& signal, double period_s = 0.0);

/// A copy of `d` with a new external input `input`; every consumer of `signal` sees
/// signal + weight * input.
Diagram add_input(const Diagram& d, const std::string& signal, const std::string& input,
                  double weight);

}  // namespace jointrig::analysis
