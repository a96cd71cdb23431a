#pragma once
// The REST API under /api/v1: every route, its role, and its translation to LabApi. The same
// list is described by openapi.json (served at /api/v1/openapi.json); a test keeps the two equal.

#include <string>

#include "web/lab_api.hpp"
#include "web/router.hpp"

namespace jointrig::web {

/// Registers every /api/v1 route on `router`, calling `lab`.
void add_api_routes(Router& router, LabApi& lab);

/// The OpenAPI 3 document (embedded from web/openapi.json).
const std::string& openapi_document();

/// Samples as CSV: a header "t_s,<channels>" and one row per (decimated) sample.
std::string samples_csv(const SampleSet& s);
/// Samples as JSON: {"period_s", "decimate", "first_index", "t_s": [...], "channels": {...}}.
boost::json::value samples_json(const SampleSet& s);

}  // namespace jointrig::web
