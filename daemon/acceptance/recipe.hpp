#pragma once
// An acceptance recipe (issue 14): the battery of one joint variant, in TOML, versioned and
// content-hashed. The hash (SHA-256 of the file's bytes) goes into every result.
//
//   name = "default"            # optional; the file's stem otherwise
//   version = "1.0"             # a string or an integer
//   variant = "default"         # the joint variant it is for
//   controller = "ttc_mnc"      # the controller the battery judges
//
//   [tests.kt]                  # a test of the registry (acceptance_test.hpp), run in the
//   current_A = 2.0             #   order the file lists them; its plain keys are its settings
//   [tests.kt.kt_Nm_A]          # a table per measurement: its limits in its SI unit
//   unit = "N m/A"              #   required, equal to the test's unit
//   low = 0.46                  #   low and/or high; low <= high
//   high = 0.52
//   marginal = 0.005            #   optional guard band inside the limits (MARGINAL)
//
// Every measurement a test promises must have limits, so that no measurement goes unjudged.
// Every refusal is a FieldError naming the field: "tests.kt.kt_Nm_A.low", "tests.foo",
// "controller". Limits are checked by expectations' check_limits(), the one mechanism.

#include <boost/json/object.hpp>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/acceptance/acceptance_test.hpp"
#include "daemon/plan/expectations.hpp"

namespace jointrig::acceptance {

/// How the battery finds a test by its recipe name: find_test in production, fakes in tests.
using TestLookup = std::function<const AcceptanceTest*(std::string_view)>;

struct MeasurementLimits {
  std::string name;  ///< as the test's MeasurementSpec
  std::string unit;  ///< SI, equal to the spec's
  ExpectLimits limits;
};

struct RecipeTest {
  std::string name;                         ///< the registry's name
  boost::json::object settings;             ///< the plain keys of [tests.<name>]
  std::vector<MeasurementLimits> measures;  ///< in the test's measurements() order
};

struct Recipe {
  std::string name;
  std::string version;
  std::string variant;
  std::string controller;
  std::string sha256;             ///< of the file's bytes, 64 lowercase hex digits
  std::string source;             ///< the path it was read from, or what the caller named it
  std::vector<RecipeTest> tests;  ///< in the file's order
};

/// SHA-256 of `bytes` as 64 lowercase hex digits (OpenSSL EVP).
std::string sha256_hex(std::string_view bytes);

/// Parses and checks recipe text. `source` names it in messages; `default_name` is used when
/// the recipe has no `name`. Throws FieldError naming the field.
Recipe parse_recipe(std::string_view text, const std::string& source,
                    const std::string& default_name, const TestLookup& lookup);

/// Reads a recipe file (its stem is the default name). Throws FieldError (field "--recipe" when
/// the file cannot be read).
Recipe load_recipe(const std::filesystem::path& file, const TestLookup& lookup);

/// The recipe as TOML text that parse_recipe() reads back to the same recipe (without its hash:
/// that is of the text).
std::string recipe_toml(const Recipe& recipe);

/// The recipe's identity for results: {"name", "version", "variant", "controller", "sha256",
/// "source"}.
boost::json::object recipe_json(const Recipe& recipe);

}  // namespace jointrig::acceptance
