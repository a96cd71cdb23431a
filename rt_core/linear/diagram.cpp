#include "rt_core/linear/diagram.hpp"

#include <algorithm>
#include <stdexcept>

namespace jointrig {

namespace {

[[noreturn]] void fail(const std::string& why) {
  throw std::invalid_argument("diagram: " + why);
}

// Signal numbering shared by linear_model() and DiagramRuntime: external inputs first, then the
// outputs of each node in node order.
struct SignalTable {
  std::map<std::string, int> index;
  std::vector<int> node_output_offset;  // first signal index of each node's outputs
  int external = 0;
  int total = 0;

  explicit SignalTable(const Diagram& d) {
    for (const auto& name : d.inputs()) index.emplace(name, total++);
    external = total;
    for (const auto& node : d.nodes()) {
      node_output_offset.push_back(total);
      for (const auto& name : node.outputs) index.emplace(name, total++);
    }
  }
  [[nodiscard]] int at(const std::string& name, const std::string& where) const {
    const auto it = index.find(name);
    if (it == index.end()) fail("signal '" + name + "' used by " + where + " is never defined");
    return it->second;
  }
};

}  // namespace

void Diagram::define(const std::string& signal) {
  if (signal.empty()) fail("empty signal name");
  if (++defined_[signal] > 1) fail("signal '" + signal + "' is defined twice");
}

Diagram& Diagram::input(const std::string& name) {
  define(name);
  inputs_.push_back(name);
  return *this;
}

Diagram& Diagram::block(const std::string& name, StateSpace continuous, std::vector<std::string> in,
                        std::vector<std::string> out) {
  continuous.validate("block '" + name + "'");
  if (continuous.is_discrete()) fail("block '" + name + "' must be given in continuous time");
  if (static_cast<int>(in.size()) != continuous.inputs() ||
      static_cast<int>(out.size()) != continuous.outputs()) {
    fail("block '" + name + "' has " + std::to_string(continuous.inputs()) + " inputs and " +
         std::to_string(continuous.outputs()) + " outputs, wired to " + std::to_string(in.size()) +
         " and " + std::to_string(out.size()) + " signals");
  }
  if (find(name) != nullptr) fail("block name '" + name + "' is used twice");
  for (const auto& s : out) define(s);
  nodes_.push_back({name, std::move(continuous), std::move(in), std::move(out)});
  return *this;
}

Diagram& Diagram::delay(const std::string& out, int samples, const std::string& in) {
  if (samples < 1) fail("delay '" + out + "' must be of at least one sample");
  const std::string name = "delay:" + out;
  if (find(name) != nullptr) fail("block name '" + name + "' is used twice");
  const auto n = static_cast<Eigen::Index>(samples);
  // x[k+1] = S x[k] + e1 u[k], y[k] = x_N[k]: x_i[k] = u[k - i].
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  a.diagonal(-1).setOnes();
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 1);
  b(0, 0) = 1.0;
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(1, n);
  c(0, n - 1) = 1.0;
  define(out);
  nodes_.push_back({name, StateSpace(a, b, c, Eigen::MatrixXd::Zero(1, 1)), {in}, {out}, samples});
  return *this;
}

Diagram& Diagram::node(const Node& n, std::vector<std::string> in, std::vector<std::string> out) {
  if (n.delay_samples == 0) return block(n.name, n.model, std::move(in), std::move(out));
  if (in.size() != 1 || out.size() != 1) fail("delay '" + n.name + "' has one input and output");
  const std::size_t before = nodes_.size();
  delay(out.front(), n.delay_samples, in.front());
  nodes_[before].name = n.name;
  return *this;
}

Diagram& Diagram::sum(const std::string& out,
                      const std::vector<std::pair<double, std::string>>& terms) {
  if (terms.empty()) fail("sum '" + out + "' has no terms");
  Eigen::MatrixXd d(1, static_cast<Eigen::Index>(terms.size()));
  std::vector<std::string> in;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    d(0, static_cast<Eigen::Index>(i)) = terms[i].first;
    in.push_back(terms[i].second);
  }
  return block("sum:" + out, StateSpace::gain(d), std::move(in), {out});
}

Diagram& Diagram::output(const std::string& name) {
  outputs_.push_back(name);
  return *this;
}

Diagram& Diagram::include(const Diagram& sub, const std::string& prefix,
                          const std::map<std::string, std::string>& bind) {
  auto rename = [&](const std::string& s) {
    const bool is_input = std::find(sub.inputs_.begin(), sub.inputs_.end(), s) != sub.inputs_.end();
    if (!is_input) return prefix + s;
    const auto it = bind.find(s);
    if (it == bind.end()) fail("include '" + prefix + "': input '" + s + "' is not bound");
    return it->second;
  };
  for (const auto& [from, to] : bind) {
    if (std::find(sub.inputs_.begin(), sub.inputs_.end(), from) == sub.inputs_.end()) {
      std::string message = "include '" + prefix + "': '";
      message += from;
      message += "' is not an input of the included diagram";
      fail(message);
    }
  }
  for (const auto& node : sub.nodes_) {
    std::vector<std::string> in;
    std::vector<std::string> out;
    for (const auto& s : node.inputs) in.push_back(rename(s));
    for (const auto& s : node.outputs) out.push_back(rename(s));
    Node renamed = node;
    renamed.name = prefix + node.name;
    this->node(renamed, std::move(in), std::move(out));
  }
  for (const auto& s : sub.applied_commands_) applied_command(rename(s));
  for (const auto& b : sub.back_calculations_) back_calculation(prefix + b.block, b.column);
  return *this;
}

Diagram& Diagram::applied_command(const std::string& signal) {
  if (signal.empty()) fail("empty applied command signal name");
  if (std::find(applied_commands_.begin(), applied_commands_.end(), signal) ==
      applied_commands_.end()) {
    applied_commands_.push_back(signal);
  }
  return *this;
}

Diagram& Diagram::back_calculation(const std::string& block_name, Eigen::VectorXd column) {
  const Node* node = find(block_name);
  if (node == nullptr) fail("back calculation for unknown block '" + block_name + "'");
  if (column.size() != node->model.states() || column.size() == 0) {
    fail("back calculation for block '" + block_name + "' has " + std::to_string(column.size()) +
         " entries for " + std::to_string(node->model.states()) + " states");
  }
  if (!column.allFinite()) fail("back calculation for block '" + block_name + "' is not finite");
  back_calculations_.push_back({block_name, std::move(column)});
  return *this;
}

const Diagram::Node* Diagram::find(const std::string& node_name) const {
  for (const auto& n : nodes_) {
    if (n.name == node_name) return &n;
  }
  return nullptr;
}

void Diagram::check() const {
  const SignalTable table(*this);
  for (const auto& node : nodes_) {
    for (const auto& s : node.inputs) (void)table.at(s, "block '" + node.name + "'");
  }
  for (const auto& s : outputs_) (void)table.at(s, "the diagram outputs");
}

StateSpace Diagram::linear_model(double period_s,
                                 const std::vector<std::string>& extra_outputs) const {
  check();
  const SignalTable table(*this);
  std::vector<StateSpace> models;
  int nx = 0;
  int nu = 0;
  int ny = 0;
  for (const auto& node : nodes_) {
    if (node.delay_samples > 0) {
      if (!(period_s > 0.0)) {
        fail("'" + node.name + "' is a delay of " + std::to_string(node.delay_samples) +
             " samples, which has no continuous-time model (use the discrete model)");
      }
      StateSpace shift = node.model;
      shift.period_s = period_s;
      models.push_back(std::move(shift));
    } else {
      models.push_back(period_s > 0.0 ? discretize_zoh(node.model, period_s) : node.model);
    }
    nx += models.back().states();
    nu += models.back().inputs();
    ny += models.back().outputs();
  }
  const int nw = table.external;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(nx, nx);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(nx, nu);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(ny, nx);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(ny, nu);
  Eigen::MatrixXd my = Eigen::MatrixXd::Zero(nu, ny);  // node inputs from node outputs
  Eigen::MatrixXd mw = Eigen::MatrixXd::Zero(nu, nw);  // node inputs from external inputs
  int ox = 0;
  int ou = 0;
  int oy = 0;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const StateSpace& m = models[i];
    a.block(ox, ox, m.states(), m.states()) = m.A;
    b.block(ox, ou, m.states(), m.inputs()) = m.B;
    c.block(oy, ox, m.outputs(), m.states()) = m.C;
    d.block(oy, ou, m.outputs(), m.inputs()) = m.D;
    for (int k = 0; k < m.inputs(); ++k) {
      const int s = table.at(nodes_[i].inputs[k], "block '" + nodes_[i].name + "'");
      if (s < nw) {
        mw(ou + k, s) = 1.0;
      } else {
        my(ou + k, s - nw) = 1.0;
      }
    }
    ox += m.states();
    ou += m.inputs();
    oy += m.outputs();
  }
  // y = C x + D u, u = My y + Mw w  =>  (I - D My) y = C x + D Mw w.
  const Eigen::MatrixXd loop = Eigen::MatrixXd::Identity(ny, ny) - d * my;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(loop);
  if (ny > 0 && !lu.isInvertible()) fail("algebraic loop without a unique solution");
  // Eigen's solvers do not accept right-hand sides without columns; those have nothing to solve.
  auto solve = [&](const Eigen::MatrixXd& rhs) {
    return ny > 0 && rhs.cols() > 0 ? Eigen::MatrixXd(lu.solve(rhs))
                                    : Eigen::MatrixXd::Zero(ny, rhs.cols()).eval();
  };
  const Eigen::MatrixXd yx = solve(c);
  const Eigen::MatrixXd yw = solve(d * mw);
  const Eigen::MatrixXd uw = my * yw + mw;
  StateSpace sys;
  sys.period_s = period_s;
  sys.A = a + b * my * yx;
  sys.B = b * uw;
  std::vector<std::string> outs = outputs_;
  outs.insert(outs.end(), extra_outputs.begin(), extra_outputs.end());
  sys.C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(outs.size()), nx);
  sys.D = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(outs.size()), nw);
  for (std::size_t r = 0; r < outs.size(); ++r) {
    const int s = table.at(outs[r], "the diagram outputs");
    const auto row = static_cast<Eigen::Index>(r);
    if (s < nw) {
      sys.D(row, s) = 1.0;
    } else {
      sys.C.row(row) = yx.row(s - nw);
      sys.D.row(row) = yw.row(s - nw);
    }
  }
  return sys;
}

namespace {

// Throws if a cycle of signals passes through feedthrough only (D != 0 on every edge): such a
// loop has no evaluation order sample by sample. ZOH leaves D as it is, so the continuous models
// tell. Kahn's algorithm on the feedthrough edges.
void reject_algebraic_loops(const Diagram& diagram, const SignalTable& table) {
  const auto& nodes = diagram.nodes();
  const std::size_t n = nodes.size();
  std::vector<int> producer(static_cast<std::size_t>(table.total), -1);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < nodes[i].outputs.size(); ++k) {
      producer[static_cast<std::size_t>(table.node_output_offset[i]) + k] = static_cast<int>(i);
    }
  }
  std::vector<std::vector<int>> dependents(n);
  std::vector<int> pending(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::MatrixXd& d = nodes[i].model.D;
    for (std::size_t k = 0; k < nodes[i].inputs.size(); ++k) {
      const int s = table.at(nodes[i].inputs[k], "block '" + nodes[i].name + "'");
      const int p = producer[static_cast<std::size_t>(s)];
      if (p >= 0 && (d.col(static_cast<Eigen::Index>(k)).array() != 0.0).any()) {
        dependents[static_cast<std::size_t>(p)].push_back(static_cast<int>(i));
        ++pending[i];
      }
    }
  }
  std::vector<int> ready;
  for (std::size_t i = 0; i < n; ++i) {
    if (pending[i] == 0) ready.push_back(static_cast<int>(i));
  }
  std::size_t ordered = 0;
  while (!ready.empty()) {
    const int i = ready.back();
    ready.pop_back();
    ++ordered;
    for (const int j : dependents[static_cast<std::size_t>(i)]) {
      if (--pending[static_cast<std::size_t>(j)] == 0) ready.push_back(j);
    }
  }
  if (ordered != n) {
    std::string names;
    for (std::size_t i = 0; i < n; ++i) {
      if (pending[i] > 0) names += (names.empty() ? "" : ", ") + nodes[i].name;
    }
    fail("algebraic loop through " + names);
  }
}

// d x[k+1] / d e for the output applied as y + e (Diagram::applied_command and
// Diagram::back_calculation). `sys` is linear_model(period_s) with every signal as an extra
// output, in signal-index order after the diagram's outputs.
Eigen::VectorXd saturation_feedback(const Diagram& diagram, const SignalTable& table,
                                    const StateSpace& sys, double period_s) {
  Eigen::VectorXd column = Eigen::VectorXd::Zero(sys.states());
  const auto& applied = diagram.applied_commands();
  if (!applied.empty()) {
    if (diagram.outputs().size() != 1) fail("an applied command needs a single diagram output");
    const auto ny = static_cast<Eigen::Index>(diagram.outputs().size());
    const auto equal_to_output = [&](Eigen::Index row) {
      const double scale = std::max(1.0, sys.C.row(0).norm() + sys.D.row(0).norm());
      return (sys.C.row(row) - sys.C.row(0)).norm() + (sys.D.row(row) - sys.D.row(0)).norm() <=
             1e-9 * scale;
    };
    for (const auto& s : applied) {
      if (!equal_to_output(ny + table.at(s, "the applied commands"))) {
        fail("applied command '" + s + "' is not a copy of the output '" +
             diagram.outputs().front() + "'");
      }
    }
    // The same diagram with every read of an applied command fed from one more input: the
    // column of that input is the states' sensitivity to what the observers are told.
    const std::string fed = "<applied command>";
    Diagram cut;
    for (const auto& name : diagram.inputs()) cut.input(name);
    cut.input(fed);
    for (const auto& node : diagram.nodes()) {
      std::vector<std::string> in = node.inputs;
      for (auto& s : in) {
        if (std::find(applied.begin(), applied.end(), s) != applied.end()) s = fed;
      }
      cut.node(node, std::move(in), node.outputs);
    }
    for (const auto& name : diagram.outputs()) cut.output(name);
    const StateSpace m = cut.linear_model(period_s);
    column += m.B.col(m.inputs() - 1);
  }
  // Back-calculation: the block's continuous column, held over the period (exact ZOH like the
  // block itself), at the block's states (linear_model() stacks them in node order).
  for (const auto& b : diagram.back_calculations()) {
    Eigen::Index offset = 0;
    for (const auto& node : diagram.nodes()) {
      const Eigen::Index n = node.model.states();
      if (node.name == b.block) {
        const StateSpace tracking{node.model.A, b.column, Eigen::MatrixXd::Zero(1, n),
                                  Eigen::MatrixXd::Zero(1, 1)};
        column.segment(offset, n) += discretize_zoh(tracking, period_s).B.col(0);
        break;
      }
      offset += n;
    }
  }
  return column;
}

}  // namespace

DiagramRuntime::DiagramRuntime(const Diagram& diagram, double period_s) : period_s_(period_s) {
  if (!(period_s > 0.0)) fail("runtime period must be positive");
  diagram.check();
  const SignalTable table(diagram);
  reject_algebraic_loops(diagram, table);
  index_ = table.index;

  // Every signal as an extra output, in signal-index order, for signal().
  std::vector<std::string> names(static_cast<std::size_t>(table.total));
  for (const auto& [name, i] : table.index) names[static_cast<std::size_t>(i)] = name;
  const StateSpace sys = diagram.linear_model(period_s, names);
  nx_ = sys.states();
  ny_ = static_cast<Eigen::Index>(diagram.outputs().size());
  const Eigen::Index nw = sys.inputs();

  // z = [x; inputs some block reads; the others]: the product covers the first nz_ entries.
  std::vector<Eigen::Index> used;
  std::vector<Eigen::Index> unused;
  for (Eigen::Index j = 0; j < nw; ++j) {
    const bool read =
        (sys.B.col(j).array() != 0.0).any() || (sys.D.col(j).topRows(ny_).array() != 0.0).any();
    (read ? used : unused).push_back(j);
  }
  nz_ = nx_ + static_cast<Eigen::Index>(used.size());
  input_slot_.assign(static_cast<std::size_t>(nw), 0);
  Eigen::MatrixXd ab(nx_ + sys.outputs(), nx_ + nw);  // rows: x[k+1], y, signals
  ab << sys.A, sys.B, sys.C, sys.D;
  Eigen::MatrixXd permuted(ab.rows(), ab.cols());
  permuted.leftCols(nx_) = ab.leftCols(nx_);
  Eigen::Index slot = nx_;
  for (const auto list : {&used, &unused}) {
    for (const Eigen::Index j : *list) {
      input_slot_[static_cast<std::size_t>(j)] = slot;
      permuted.col(slot++) = ab.col(nx_ + j);
    }
  }
  // Rows padded with zeros to whole groups of kLanes: step() has a product for each such count.
  const Eigen::Index rows = nx_ + ny_;
  const Eigen::Index padded = (rows + kLanes - 1) / kLanes * kLanes;
  step_ = Eigen::MatrixXd::Zero(padded, nz_);
  step_.topRows(rows) = permuted.topLeftCorner(rows, nz_);
  signals_ = permuted.bottomRows(sys.outputs() - ny_);
  z_ = Eigen::VectorXd::Zero(nx_ + nw);
  next_ = Eigen::VectorXd::Zero(padded);
  feedback_ = saturation_feedback(diagram, table, sys, period_s);
}

namespace {

// out = m z for a column-major m of Rows rows (a compile-time count: the accumulators stay in
// registers and the row loop unrolls into vector instructions). Eigen's general kernel costs more
// than the product itself at these sizes.
template <int Rows>
void column_product(const double* m, const double* z, Eigen::Index cols, double* out) noexcept {
  using Column = Eigen::Matrix<double, Rows, 1>;
  Column acc = Column::Zero();
  for (Eigen::Index j = 0; j < cols; ++j, m += Rows) acc += Eigen::Map<const Column>(m) * z[j];
  Eigen::Map<Column>{out} = acc;
}

}  // namespace

void DiagramRuntime::step(std::span<const double> inputs, std::span<double> outputs) noexcept {
  double* z = z_.data();
  double* next = next_.data();
  std::copy_n(next, nx_, z);  // x[k]
  for (std::size_t i = 0; i < input_slot_.size(); ++i) z[input_slot_[i]] = inputs[i];
  switch (step_.rows()) {
    case kLanes:
      column_product<kLanes>(step_.data(), z, nz_, next);
      break;
    case Eigen::Index{2} * kLanes:
      column_product<2 * kLanes>(step_.data(), z, nz_, next);
      break;
    case Eigen::Index{3} * kLanes:
      column_product<3 * kLanes>(step_.data(), z, nz_, next);
      break;
    case Eigen::Index{4} * kLanes:
      column_product<4 * kLanes>(step_.data(), z, nz_, next);
      break;
    default:
      next_.noalias() = step_ * z_.head(nz_);
  }
  std::copy_n(next + nx_, ny_, outputs.data());
}

void DiagramRuntime::feed_back(double excess) noexcept {
  if (excess == 0.0) return;  // not limited: the state stays exactly as step() left it
  double* next = next_.data();
  const double* column = feedback_.data();
  for (Eigen::Index i = 0; i < nx_; ++i) next[i] += column[i] * excess;
}

void DiagramRuntime::reset() noexcept {
  z_.setZero();
  next_.setZero();
}

double DiagramRuntime::signal(int index) const noexcept {
  return signals_.row(index).dot(z_);
}

int DiagramRuntime::signal_index(const std::string& name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? -1 : it->second;
}

}  // namespace jointrig
