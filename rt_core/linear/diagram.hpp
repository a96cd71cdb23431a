#pragma once
// A block diagram as a netlist of named signals: linear blocks (each given by its continuous-time
// state-space model), weighted sums, external inputs and outputs. It is written once per
// controller and used twice:
//  - DiagramRuntime runs it in the tick, each block discretised by exact ZOH at Ts (compiled into
//    one discrete state space, the interconnection solved once);
//  - Diagram::linear_model() interconnects the same blocks into one state-space system, in
//    continuous time or at Ts, for the linear analysis (a plant can be added as one more block).
// So the analysis sees exactly the structure that the tick runs, with no second set of formulas.

#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Diagram {
 public:
  struct Node {
    std::string name;
    StateSpace model;  ///< continuous time
    std::vector<std::string> inputs;
    std::vector<std::string> outputs;
    /// 0 for a block. N > 0: a delay of N samples, y[k] = u[k - N], which has no continuous-time
    /// model; `model` is then its shift register in samples (N states, no feedthrough), used as
    /// it is by linear_model(period_s > 0).
    int delay_samples = 0;
  };

  /// Declares an external input signal; inputs keep the order in which they are declared.
  Diagram& input(const std::string& name);
  /// Adds a linear block; its inputs may name signals that are defined later (feedback).
  Diagram& block(const std::string& name, StateSpace continuous, std::vector<std::string> inputs,
                 std::vector<std::string> outputs);
  /// Defines signal `out` = `in` delayed by `samples` (>= 1) periods, y[k] = u[k - samples]:
  /// z^-samples, a sampled-data element (a drive that applies its target at the next SYNC) with
  /// no continuous-time model, so only linear_model(period_s > 0) accepts a diagram with one.
  Diagram& delay(const std::string& out, int samples, const std::string& in);
  /// Adds a copy of `node` (a block or a delay) wired to `inputs` and `outputs`: what a
  /// transformation of the diagram (a loop cut, a rerouted input) uses to rebuild it.
  Diagram& node(const Node& node, std::vector<std::string> inputs,
                std::vector<std::string> outputs);
  /// Defines signal `out` = sum of weight * signal over `terms`.
  Diagram& sum(const std::string& out, const std::vector<std::pair<double, std::string>>& terms);
  /// Defines signal `out` = k * `in`.
  Diagram& gain(const std::string& out, double k, const std::string& in) {
    return sum(out, {{k, in}});
  }
  /// Marks an existing (or later defined) signal as a diagram output, in declaration order.
  Diagram& output(const std::string& name);
  /// Copies the nodes of `sub` into this diagram. Signals of `sub` are renamed prefix + name,
  /// except its inputs, which are bound to signals of this diagram by `bind` (sub input -> signal
  /// here). The outputs of `sub` are then available here as prefix + name.
  /// Its applied commands and back-calculations come along, renamed the same way.
  Diagram& include(const Diagram& sub, const std::string& prefix,
                   const std::map<std::string, std::string>& bind);

  // Saturation feedback: what the tick does when it applies the diagram's (single) output
  // limited, u_applied = u + e. None of it is part of linear_model(): the linear analysis is that
  // of the unlimited loop. DiagramRuntime::feed_back() applies it (see controller.hpp).

  /// Declares that `signal` is the command as the tick applies it, a copy of the diagram's
  /// output: when the output is limited, the blocks that read `signal` (the observers fed with
  /// the controller's own i_q^ref) are told u + e instead of u. The runtime checks that `signal`
  /// equals the output.
  Diagram& applied_command(const std::string& signal);
  /// Back-calculation anti-windup: while the output is limited by e, the state derivative of
  /// block `block_name` gets `column` * e (`column` in the block's continuous state coordinates,
  /// per unit of the output; the block's model documents what it is and why).
  Diagram& back_calculation(const std::string& block_name, Eigen::VectorXd column);

  struct BackCalculation {
    std::string block;
    Eigen::VectorXd column;
  };
  [[nodiscard]] const std::vector<std::string>& applied_commands() const {
    return applied_commands_;
  }
  [[nodiscard]] const std::vector<BackCalculation>& back_calculations() const {
    return back_calculations_;
  }

  [[nodiscard]] const std::vector<std::string>& inputs() const { return inputs_; }
  [[nodiscard]] const std::vector<std::string>& outputs() const { return outputs_; }
  [[nodiscard]] const std::vector<Node>& nodes() const { return nodes_; }
  [[nodiscard]] const Node* find(const std::string& node_name) const;

  /// The interconnected linear system from inputs() to outputs(): continuous if period_s == 0,
  /// else every block discretised by ZOH at period_s (the loop that DiagramRuntime runs) and every
  /// delay as its shift register. Extra outputs may name any internal signal. Throws on undefined
  /// signals, algebraic loops that cannot be solved, and a delay in continuous time.
  [[nodiscard]] StateSpace linear_model(double period_s = 0.0,
                                        const std::vector<std::string>& extra_outputs = {}) const;

  /// Checks that every signal is defined exactly once and every reference resolves; throws
  /// std::invalid_argument naming the signal.
  void check() const;

 private:
  void define(const std::string& signal);
  std::vector<std::string> inputs_;
  std::vector<std::string> outputs_;
  std::vector<Node> nodes_;
  std::map<std::string, int> defined_;  // signal -> count of definitions
  std::vector<std::string> applied_commands_;
  std::vector<BackCalculation> back_calculations_;
};

/// Runs a Diagram sample by sample. Built (and allocated) outside the tick; step() is noexcept
/// and allocation-free.
///
/// The blocks are not stepped one by one: the constructor compiles the diagram into the one
/// discrete state space that linear_model(period_s) returns (every block discretised by exact
/// ZOH, the interconnection solved once), z = [x[k]; w[k]]:
///   [x[k+1]; y[k]] = [[Ad Bd]; [C D]] z
/// one dense product per sample instead of a gather, two products and a scatter per block. It is
/// the same linear map as stepping the blocks in feedthrough order, up to rounding. Inputs that
/// no block reads are left out of the product, so that a value there (even a NaN from a channel
/// that a rig does not measure) cannot reach the outputs. A non-finite value in an input that
/// some block reads reaches every output (0 * NaN in the product), where stepping the blocks
/// would have kept it to the blocks downstream; the supervisor trips on the non-finite command.
/// Internal signals are rows [C_s D_s] of the same model, evaluated only when signal() asks.
class DiagramRuntime {
 public:
  DiagramRuntime() = default;
  /// Throws std::invalid_argument on undefined signals and on algebraic loops (a feedthrough
  /// cycle), naming the blocks, as a sample-by-sample implementation could not run them.
  DiagramRuntime(const Diagram& diagram, double period_s);

  /// One sample: reads inputs (in Diagram::inputs() order), writes outputs, advances states.
  void step(std::span<const double> inputs, std::span<double> outputs) noexcept;
  /// After step(): the output was applied as y + excess (limited). Corrects the state step just
  /// taken, x[k+1] += s excess, s the precomputed column of the diagram's saturation feedback
  /// (Diagram::applied_command, Diagram::back_calculation). excess == 0 leaves every state bit
  /// for bit as step() left it. The signals of the last step (signal()) are not changed.
  void feed_back(double excess) noexcept;
  void reset() noexcept;

  /// Index of a named signal, for reading internal signals (estimates) after step(); -1 if none.
  [[nodiscard]] int signal_index(const std::string& name) const;
  /// The signal's value in the last step() (0 before the first and after reset()).
  [[nodiscard]] double signal(int index) const noexcept;
  [[nodiscard]] std::size_t input_count() const { return input_slot_.size(); }
  [[nodiscard]] std::size_t output_count() const { return static_cast<std::size_t>(ny_); }
  [[nodiscard]] int states() const { return static_cast<int>(nx_); }
  [[nodiscard]] double period_s() const { return period_s_; }

 private:
  static constexpr int kLanes = 4;  // step_ has a multiple of kLanes rows
  double period_s_ = 0.0;
  Eigen::Index nx_ = 0;       // states
  Eigen::Index ny_ = 0;       // outputs
  Eigen::Index nz_ = 0;       // states + inputs that some block reads
  Eigen::MatrixXd step_;      // [[Ad Bd]; [C D]] over the first nz_ entries of z_, zero-padded rows
  Eigen::MatrixXd signals_;   // one row [C_s D_s] per signal, over all of z_
  Eigen::VectorXd z_;         // [x[k]; used inputs; unused inputs] of the last sample
  Eigen::VectorXd next_;      // [x[k+1]; y[k]; padding]
  Eigen::VectorXd feedback_;  // d x[k+1] / d excess (feed_back())
  std::vector<Eigen::Index> input_slot_;  // position of each diagram input in z_
  std::map<std::string, int> index_;
};

}  // namespace jointrig
