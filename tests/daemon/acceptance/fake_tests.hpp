#pragma once
// Fake acceptance tests for the recipe, battery and report tests: each returns what it is told,
// or throws, and counts its runs. They do not touch the executor unless told to.

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "daemon/acceptance/acceptance_test.hpp"
#include "daemon/acceptance/recipe.hpp"

namespace jointrig::acceptance::testing {

class FakeTest final : public AcceptanceTest {
 public:
  using Body = std::function<TestOutput(TestContext&)>;
  FakeTest(std::string name, std::vector<MeasurementSpec> specs, Body body, bool gate = false)
      : name_(std::move(name)), specs_(std::move(specs)), body_(std::move(body)), gate_(gate) {}

  [[nodiscard]] std::string_view name() const override { return name_; }
  [[nodiscard]] bool is_gate() const override { return gate_; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override { return specs_; }
  TestOutput run(TestContext& ctx) const override {
    ++runs;
    return body_(ctx);
  }

  mutable int runs = 0;

 private:
  std::string name_;
  std::vector<MeasurementSpec> specs_;
  Body body_;
  bool gate_;
};

/// Returns fixed values for its measurements.
inline FakeTest::Body returns(std::vector<std::pair<std::string, double>> values,
                              boost::json::object identified = {}) {
  return [values = std::move(values), identified = std::move(identified)](TestContext&) {
    TestOutput out;
    for (const auto& [n, v] : values) out.measurements.push_back({n, "", v, "fake"});
    out.identified = identified;
    return out;
  };
}

/// A lookup over a set of fakes.
class FakeRegistry {
 public:
  FakeTest& add(FakeTest t) {
    auto [it, inserted] = tests_.emplace(std::string(t.name()), std::move(t));
    return it->second;
  }
  [[nodiscard]] TestLookup lookup() const {
    return [this](std::string_view n) -> const AcceptanceTest* {
      const auto it = tests_.find(std::string(n));
      return it == tests_.end() ? nullptr : &it->second;
    };
  }
  FakeTest& at(const std::string& n) { return tests_.at(n); }

 private:
  std::map<std::string, FakeTest> tests_;
};

}  // namespace jointrig::acceptance::testing
