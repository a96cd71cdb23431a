#include "rt_core/analysis/loop_cut.hpp"

#include <algorithm>
#include <stdexcept>

namespace jointrig::analysis {

namespace {

bool produced_by_block(const Diagram& d, const std::string& signal) {
  return std::any_of(d.nodes().begin(), d.nodes().end(), [&](const Diagram::Node& n) {
    return std::find(n.outputs.begin(), n.outputs.end(), signal) != n.outputs.end();
  });
}

bool consumed(const Diagram& d, const std::string& signal) {
  return std::any_of(d.nodes().begin(), d.nodes().end(), [&](const Diagram::Node& n) {
    return std::find(n.inputs.begin(), n.inputs.end(), signal) != n.inputs.end();
  });
}

}  // namespace

Diagram reroute(const Diagram& d, const std::string& signal, const std::string& replacement) {
  Diagram out;
  for (const auto& name : d.inputs()) out.input(name);
  for (const auto& node : d.nodes()) {
    std::vector<std::string> in = node.inputs;
    std::replace(in.begin(), in.end(), signal, replacement);
    out.node(node, std::move(in), node.outputs);
  }
  for (const auto& name : d.outputs()) out.output(name);
  return out;
}

StateSpace open_loop(const Diagram& d, const std::string& signal, double period_s) {
  if (!produced_by_block(d, signal)) {
    throw std::invalid_argument("loop cut: signal '" + signal + "' is not produced by a block");
  }
  if (!consumed(d, signal)) {
    throw std::invalid_argument("loop cut: signal '" + signal + "' is not used by any block");
  }
  const std::string cut = signal + "@cut";
  Diagram c = reroute(d, signal, cut);
  c.input(cut);
  const StateSpace sys = c.linear_model(period_s, {signal});
  StateSpace l = sys.siso(sys.outputs() - 1, sys.inputs() - 1);
  l.C = -l.C;
  l.D = -l.D;
  return l;
}

Diagram add_input(const Diagram& d, const std::string& signal, const std::string& input,
                  double weight) {
  const std::string fed = signal + "+" + input;
  Diagram out = reroute(d, signal, fed);
  out.input(input);
  out.sum(fed, {{1.0, signal}, {weight, input}});
  return out;
}

}  // namespace jointrig::analysis
