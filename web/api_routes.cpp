#include "web/api_routes.hpp"

#include <algorithm>
#include <boost/json.hpp>
#include <charconv>
#include <cmath>
#include <sstream>

#include "web/api_error.hpp"
#include "web/example_plans_embedded.hpp"  // generated: kExamplePlansJson
#include "web/json_text.hpp"
#include "web/openapi_embedded.hpp"  // generated: kOpenApiJson
#include "web/sample_stream.hpp"

namespace jointrig::web {

namespace http = boost::beast::http;
namespace json = boost::json;

namespace {

Response ok(const json::value& v, unsigned status = 200) {
  return Response::json(json_text(v), status);
}

std::int64_t id_of(const Request& r) {
  const std::string& s = r.params.at("id");
  std::int64_t id = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), id);
  if (ec != std::errc() || p != s.data() + s.size() || id <= 0) {
    throw ApiError::bad_request("experiment id must be a positive integer, got '" + s + "'", "id");
  }
  return id;
}

std::int64_t acceptance_id_of(const Request& r) {
  const std::string& s = r.params.at("id");
  std::int64_t id = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), id);
  if (ec != std::errc() || p != s.data() + s.size() || id <= 0) {
    throw ApiError::bad_request("acceptance id must be a positive integer, got '" + s + "'", "id");
  }
  return id;
}

// Overriding the pre-run stability check is an admin's decision (issue 13): an operator's plan
// with "override_stability": true is refused before it is checked or queued, and so is an
// operator's rerun of an admin's overridden plan.
void require_override_role(const Request& r, const json::value& plan) {
  const auto* o = plan.if_object();
  const auto* v = o != nullptr ? o->if_contains("override_stability") : nullptr;
  if (v != nullptr && v->is_bool() && v->as_bool() && r.role < Role::admin) {
    throw ApiError(403, "forbidden",
                   "override_stability: overriding the stability check needs the admin role",
                   "override_stability");
  }
}

json::value body_json(const Request& r) {
  if (r.body.empty()) throw ApiError::bad_request("a JSON body is required", "body");
  boost::system::error_code ec;
  json::value v = json::parse(r.body, ec);
  if (ec) throw ApiError::bad_request("body is not valid JSON: " + ec.message(), "body");
  return v;
}

json::object body_object(const Request& r) {
  json::value v = body_json(r);
  if (!v.is_object()) throw ApiError::bad_request("body must be a JSON object", "body");
  return std::move(v.as_object());
}

std::size_t count_param(const Request& r, const std::string& key, std::size_t fallback,
                        std::size_t lo, std::size_t hi) {
  const auto it = r.query.find(key);
  if (it == r.query.end()) return fallback;
  std::size_t v = 0;
  const auto& s = it->second;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v < lo || v > hi) {
    throw ApiError::bad_request(key + " must be an integer in " + std::to_string(lo) + ".." +
                                    std::to_string(hi) + ", got '" + s + "'",
                                key);
  }
  return v;
}

std::optional<double> seconds_param(const Request& r, const std::string& key) {
  const auto it = r.query.find(key);
  if (it == r.query.end()) return std::nullopt;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    // Bounded so that it converts to a sample index (1e9 s is 31 years).
    if (used != it->second.size() || !std::isfinite(v) || v < 0.0 || v > 1e9) {
      throw std::invalid_argument("");
    }
    return v;
  } catch (const std::exception&) {
    throw ApiError::bad_request(key + " must be a number of seconds in [0, 1e9]", key);
  }
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

const std::string& openapi_document() {
  static const std::string doc(jointrig::kOpenApiJson);
  return doc;
}

std::string samples_csv(const SampleSet& s) {
  std::ostringstream out;
  out.precision(17);
  // The time column, unless the run recorded its own "t_s".
  const bool own_time = std::find(s.channels.begin(), s.channels.end(), "t_s") != s.channels.end();
  std::string sep = own_time ? "" : ",";
  if (!own_time) out << "t_s";
  for (std::size_t c = 0; c < s.channels.size(); ++c) out << (c == 0 ? sep : ",") << s.channels[c];
  out << "\n";
  const std::size_t rows = s.columns.empty() ? 0 : s.columns.front().size();
  for (std::size_t i = 0; i < rows; ++i) {
    if (!own_time) out << static_cast<double>(s.first_index + i * s.decimate) * s.period_s;
    for (std::size_t c = 0; c < s.columns.size(); ++c) {
      out << (c == 0 ? sep : ",") << s.columns[c][i];
    }
    out << "\n";
  }
  return out.str();
}

json::value samples_json(const SampleSet& s) {
  json::object channels;
  for (std::size_t c = 0; c < s.channels.size(); ++c) {
    json::array col;
    col.reserve(s.columns[c].size());
    for (const double v : s.columns[c]) col.emplace_back(v);
    channels[s.channels[c]] = std::move(col);
  }
  json::array t;
  const std::size_t rows = s.columns.empty() ? 0 : s.columns.front().size();
  for (std::size_t i = 0; i < rows; ++i) {
    t.emplace_back(static_cast<double>(s.first_index + i * s.decimate) * s.period_s);
  }
  return json::object{{"period_s", s.period_s},
                      {"decimate", s.decimate},
                      {"first_index", s.first_index},
                      {"t_s", std::move(t)},
                      {"channels", std::move(channels)}};
}

void add_api_routes(Router& router, LabApi& lab) {
  using http::verb;
  router.add(
      verb::get, "/api/v1/health", Role::none, [&](const Request&) { return ok(lab.health()); },
      "Liveness, version and supervisor state", Lane::urgent);
  router.add(
      verb::get, "/api/v1/openapi.json", Role::none,
      [](const Request&) { return Response::json(openapi_document()); }, "This document");
  router.add(
      verb::get, "/api/v1/rig", Role::viewer, [&](const Request&) { return ok(lab.rig()); },
      "Profile, live state, supervisor state and RT timing");
  router.add(
      verb::get, "/api/v1/plan-schema", Role::viewer,
      [&](const Request&) { return ok(lab.plan_schema()); }, "JSON Schema of plans");
  router.add(
      verb::get, "/api/v1/plans/examples", Role::viewer,
      [](const Request&) { return Response::json(std::string(jointrig::kExamplePlansJson)); },
      "The example plans of rigs/plans");

  router.add(verb::get, "/api/v1/experiments", Role::viewer, [&](const Request& r) {
    ListQuery q;
    if (r.query.count("status")) q.status = r.query.at("status");
    if (r.query.count("type")) q.type = r.query.at("type");
    q.limit = count_param(r, "limit", 50, 1, 1000);
    q.offset = count_param(r, "offset", 0, 0, SIZE_MAX);
    return Response::json(lab.list_body(q));
  });
  router.add(verb::post, "/api/v1/experiments", Role::operator_, [&](const Request& r) {
    json::value plan = body_json(r);
    require_override_role(r, plan);
    return ok(lab.submit(plan, r.caller), 201);
  });
  router.add(verb::get, "/api/v1/experiments/{id}", Role::viewer,
             [&](const Request& r) { return ok(lab.get(id_of(r))); });
  router.add(verb::post, "/api/v1/experiments/{id}/cancel", Role::operator_,
             [&](const Request& r) { return ok(lab.cancel(id_of(r), r.caller)); });
  router.add(
      verb::post, "/api/v1/experiments/{id}/abort", Role::operator_,
      [&](const Request& r) { return ok(lab.abort(id_of(r), r.caller)); }, {}, Lane::urgent);
  router.add(verb::post, "/api/v1/experiments/{id}/rerun", Role::operator_, [&](const Request& r) {
    const std::int64_t id = id_of(r);
    const json::value original = lab.get(id);
    if (const auto* plan = original.as_object().if_contains("plan")) {
      require_override_role(r, *plan);
    }
    return ok(lab.rerun(id, r.caller), 201);
  });
  router.add(verb::get, "/api/v1/experiments/{id}/samples", Role::viewer, [&](const Request& r) {
    const std::int64_t id = id_of(r);
    SampleQuery q;
    if (r.query.count("channels")) q.channels = split(r.query.at("channels"));
    q.t0_s = seconds_param(r, "t0_s");
    q.t1_s = seconds_param(r, "t1_s");
    if (q.t0_s && q.t1_s && *q.t1_s <= *q.t0_s) {
      throw ApiError::bad_request("t1_s must be after t0_s", "t1_s");
    }
    q.decimate = count_param(r, "decimate", 1, 1, 1000000);
    const std::string format = r.query.count("format") ? r.query.at("format") : "json";
    if (format != "json" && format != "csv" && format != "hdf5") {
      throw ApiError::bad_request("format must be json, csv or hdf5", "format");
    }
    if (format == "hdf5") {  // a file written by the daemon (daemon/results/hdf5_export.hpp)
      Response res{200,
                   "application/x-hdf5",
                   {},
                   {{"Content-Disposition",
                     "attachment; filename=\"experiment-" + std::to_string(id) + ".h5\""}}};
      res.stream = lab.samples_hdf5(id, q);  // written, then streamed from the file
      return res;
    }
    // Streamed: a 60 s run's JSON is 155 MB.
    Response res{200, "application/json", {}, {}};
    if (format == "csv") {
      res.content_type = "text/csv; charset=utf-8";
      res.stream = std::make_shared<CsvSampleStream>(lab.open_samples(id, q));
    } else {
      res.stream = std::make_shared<JsonSampleStream>(lab.open_samples(id, q));
    }
    return res;
  });
  router.add(verb::get, "/api/v1/experiments/{id}/metrics", Role::viewer,
             [&](const Request& r) { return ok(lab.metrics(id_of(r))); });
  router.add(verb::get, "/api/v1/experiments/{id}/frf", Role::viewer,
             [&](const Request& r) { return ok(lab.frf(id_of(r))); });

  router.add(verb::get, "/api/v1/queue", Role::viewer,
             [&](const Request&) { return ok(lab.queue()); });
  router.add(verb::post, "/api/v1/queue/pause", Role::operator_,
             [&](const Request& r) { return ok(lab.pause(r.caller)); });
  router.add(verb::post, "/api/v1/queue/resume", Role::operator_,
             [&](const Request& r) { return ok(lab.resume(r.caller)); });
  router.add(verb::post, "/api/v1/queue/move", Role::operator_, [&](const Request& r) {
    const json::object b = body_object(r);
    const auto* id = b.if_contains("id");
    const auto* pos = b.if_contains("position");
    if (id == nullptr || !id->is_int64() || id->as_int64() <= 0) {
      throw ApiError::bad_request("id must be a positive integer", "id");
    }
    if (pos == nullptr || !pos->is_int64() || pos->as_int64() < 0) {
      throw ApiError::bad_request("position must be a non-negative integer", "position");
    }
    return ok(lab.move(id->as_int64(), static_cast<std::size_t>(pos->as_int64()), r.caller));
  });

  router.add(
      verb::post, "/api/v1/analysis/{kind}", Role::viewer,
      [&](const Request& r) {
        return ok(
            lab.analysis(r.params.at("kind"), r.body.empty() ? json::object{} : body_object(r)));
      },
      {}, Lane::analysis);

  router.add(
      verb::post, "/api/v1/estop", Role::viewer,
      [&](const Request& r) { return ok(lab.estop(r.caller)); }, {}, Lane::estop);
  router.add(verb::post, "/api/v1/reset", Role::admin,
             [&](const Request& r) { return ok(lab.reset(r.caller)); });

  // Joints and their acceptance (issue 14).
  router.add(verb::get, "/api/v1/joints", Role::viewer,
             [&](const Request&) { return ok(lab.joints()); });
  router.add(verb::post, "/api/v1/joints", Role::operator_,
             [&](const Request& r) { return ok(lab.create_joint(body_object(r), r.caller), 201); });
  router.add(verb::get, "/api/v1/joints/{serial}", Role::viewer,
             [&](const Request& r) { return ok(lab.joint(r.params.at("serial"))); });
  router.add(verb::patch, "/api/v1/joints/{serial}", Role::operator_, [&](const Request& r) {
    return ok(lab.update_joint(r.params.at("serial"), body_object(r), r.caller));
  });
  router.add(verb::delete_, "/api/v1/joints/{serial}", Role::admin, [&](const Request& r) {
    return ok(lab.delete_joint(r.params.at("serial"), r.caller));
  });
  router.add(verb::get, "/api/v1/joints/{serial}/calibrations", Role::viewer,
             [&](const Request& r) { return ok(lab.calibrations(r.params.at("serial"))); });
  router.add(verb::post, "/api/v1/joints/{serial}/calibrations", Role::operator_,
             [&](const Request& r) {
               return ok(lab.add_calibration(r.params.at("serial"), body_object(r), r.caller), 201);
             });
  router.add(verb::get, "/api/v1/joints/{serial}/history", Role::viewer, [&](const Request& r) {
    std::vector<std::string> golden;
    if (const auto it = r.query.find("golden"); it != r.query.end()) {
      golden = split(it->second);
      if (golden.empty()) {
        throw ApiError::bad_request("golden must list serials separated by commas", "golden");
      }
    }
    return ok(lab.joint_history(r.params.at("serial"), golden));
  });
  router.add(verb::get, "/api/v1/recipes", Role::viewer,
             [&](const Request&) { return ok(lab.recipes()); });
  router.add(verb::post, "/api/v1/acceptance", Role::operator_, [&](const Request& r) {
    return ok(lab.submit_acceptance(body_object(r), r.caller), 202);
  });
  router.add(verb::get, "/api/v1/acceptance", Role::viewer, [&](const Request& r) {
    const auto it = r.query.find("serial");
    return ok(lab.acceptances(it == r.query.end() ? std::string() : it->second));
  });
  router.add(verb::get, "/api/v1/acceptance/{id}", Role::viewer,
             [&](const Request& r) { return ok(lab.acceptance(acceptance_id_of(r))); });
  router.add(verb::get, "/api/v1/acceptance/{id}/report", Role::viewer, [&](const Request& r) {
    const std::int64_t id = acceptance_id_of(r);
    return Response{200,
                    "application/x-ndjson",
                    lab.acceptance_report(id),
                    {{"Content-Disposition",
                      "inline; filename=\"acceptance-" + std::to_string(id) + ".ndjson\""}}};
  });
  router.add(verb::get, "/api/v1/acceptance/{id}/certificate", Role::viewer, [&](const Request& r) {
    // Self-contained: inline CSS and SVG, no script, nothing fetched.
    return Response{200,
                    "text/html; charset=utf-8",
                    lab.acceptance_certificate(acceptance_id_of(r)),
                    {{"Content-Security-Policy",
                      "default-src 'none'; style-src 'unsafe-inline'; img-src data:; "
                      "base-uri 'none'; form-action 'none'; frame-ancestors 'none'"}}};
  });
  // The bring-up check of a CAN rig (API.md "Rig check"): between experiments only.
  router.add(verb::post, "/api/v1/rig/check", Role::operator_, [&](const Request& r) {
    return ok(lab.rig_check(r.body.empty() ? json::object{} : body_object(r), r.caller));
  });

  router.add(verb::get, "/api/v1/tokens", Role::admin,
             [&](const Request&) { return ok(lab.tokens()); });
  router.add(verb::post, "/api/v1/tokens", Role::admin, [&](const Request& r) {
    const json::object b = body_object(r);
    const auto* name = b.if_contains("name");
    const auto* role = b.if_contains("role");
    if (name == nullptr || !name->is_string() || name->as_string().empty()) {
      throw ApiError::bad_request("name must be a non-empty string", "name");
    }
    if (role == nullptr || !role->is_string() || !parse_role(std::string(role->as_string()))) {
      throw ApiError::bad_request("role must be viewer, operator or admin", "role");
    }
    return ok(lab.create_token(std::string(name->as_string()), std::string(role->as_string())),
              201);
  });
  router.add(verb::delete_, "/api/v1/tokens/{name}", Role::admin,
             [&](const Request& r) { return ok(lab.revoke_token(r.params.at("name"))); });
}

}  // namespace jointrig::web
