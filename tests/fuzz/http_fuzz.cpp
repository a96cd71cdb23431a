// libFuzzer target: the HTTP request path, from raw bytes to the answer, without sockets or
// threads.
//
// The bytes are what a client sends on a connection: one HTTP/1.x request (header and body).
// They go through what web/http_session.cpp does with them, in its order:
//   1. Beast's request parser (eager, with the server's body limit): a parse error is answered
//      400/413/431 by the session, and ends the input here;
//   2. the request guard (web/request_guard.hpp): Host against the bound loopback address,
//      Origin on mutating requests, the JSON media type of a body;
//   3. to_request (web/http_session.hpp): the path's percent-decoding and the query's parsing
//      with Boost.URL (parse_query), which may refuse with ApiError;
//   4. a bearer token mapped to a role, as the session's authentication does;
//   5. the router (web/router.hpp) with every /api/v1 route (web/api_routes.cpp) over an
//      in-memory LabApi, which answers each call with a small fixed document and checks its
//      arguments as the daemon's does (ids, channels, kinds).
// Findings: a crash or sanitizer report, a hang, an exception escaping Router::dispatch (which
// never throws), an answer with a status outside 100..599, a JSON answer that is not valid
// JSON (Boost.JSON validates UTF-8: a raw byte echoed into an error is caught here), and an
// error answer without {"error": {"code", "message"}}. Commands: README.md, "Fuzzing".

#include <algorithm>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "web/api_error.hpp"
#include "web/api_routes.hpp"
#include "web/http_session.hpp"
#include "web/lab_api.hpp"
#include "web/request_guard.hpp"
#include "web/router.hpp"

namespace {

namespace http = boost::beast::http;
namespace json = boost::json;
using jointrig::web::ApiError;

[[noreturn]] void finding(const char* what) {
  (void)std::fputs(what, stderr);
  (void)std::fputc('\n', stderr);
  std::abort();
}

// The lab as a stateless fake: each call validates like the daemon's and answers a fixed shape.
class FakeLab final : public jointrig::web::LabApi {
 public:
  json::value health() override {
    return {{"status", "ok"}, {"version", "fuzz"}, {"auth", true}, {"queue", queue()}};
  }
  json::value rig() override { return {{"kind", "sim"}}; }
  json::value submit(const json::value& plan, const std::string& who) override {
    if (!plan.is_object()) throw ApiError::bad_request("a plan must be a JSON object", "plan");
    const auto* type = plan.as_object().if_contains("type");
    if (type == nullptr || !type->is_string()) {
      throw ApiError::bad_request("type is required", "type");
    }
    return experiment(1, who);
  }
  json::value list(const jointrig::web::ListQuery& q) override {
    if (q.status && *q.status != "queued" && *q.status != "completed") {
      throw ApiError::bad_request("unknown status '" + *q.status + "'", "status");
    }
    return {{"items", json::array{experiment(1, "fuzz")}},
            {"total", 1},
            {"limit", q.limit},
            {"offset", q.offset}};
  }
  json::value get(std::int64_t id) override { return experiment(known(id), "fuzz"); }
  json::value cancel(std::int64_t id, const std::string& who) override {
    return experiment(known(id), who);
  }
  json::value abort(std::int64_t id, const std::string& /*who*/) override {
    (void)known(id);
    throw ApiError::conflict("experiment " + std::to_string(id) + " is not running");
  }
  json::value rerun(std::int64_t id, const std::string& who) override {
    return experiment(known(id) + 1, who);
  }
  json::value queue() override {
    return {{"paused", false}, {"running", nullptr}, {"order", json::array{1, 2}}};
  }
  json::value pause(const std::string& /*who*/) override { return queue(); }
  json::value resume(const std::string& /*who*/) override { return queue(); }
  json::value move(std::int64_t id, std::size_t position, const std::string& /*who*/) override {
    (void)known(id);
    if (position > 1) throw ApiError::bad_request("position must be between 0 and 1", "position");
    return queue();
  }
  jointrig::web::SampleSet samples(std::int64_t id, const jointrig::web::SampleQuery& q) override {
    (void)known(id);
    jointrig::web::SampleSet s;
    s.period_s = 1.0 / 8000.0;
    s.decimate = q.decimate;
    s.channels =
        q.channels.empty() ? std::vector<std::string>{"tau_s_Nm", "omega_l_rad_s"} : q.channels;
    for (const auto& c : s.channels) {
      if (c != "tau_s_Nm" && c != "omega_l_rad_s") {
        throw ApiError::bad_request("no channel '" + c + "' in this run", "channels");
      }
    }
    const double t0 = q.t0_s.value_or(0.0);
    const double t1 = q.t1_s.value_or(0.01);
    if (t1 >= t0) {
      s.first_index = static_cast<std::uint64_t>(std::ceil(t0 / s.period_s));
      const auto rows = static_cast<std::size_t>(std::min(64.0, (t1 - t0) / s.period_s));
      s.columns.assign(s.channels.size(), std::vector<double>(rows / q.decimate, 0.5));
    } else {
      s.columns.assign(s.channels.size(), {});
    }
    return s;
  }
  json::value metrics(std::int64_t id) override {
    return {{"id", known(id)}, {"rise_time_s", 0.01}};
  }
  json::value frf(std::int64_t id) override {
    (void)known(id);
    throw ApiError::conflict("a step experiment has no frequency response");
  }
  json::value analysis(const std::string& kind, const json::object& params) override {
    if (kind != "bode" && kind != "design" && kind != "drivability") {
      throw ApiError::not_found("no analysis '" + kind + "'");
    }
    if (const auto* c = params.if_contains("controller"); c != nullptr && !c->is_object()) {
      throw ApiError::bad_request("controller must be an object", "controller");
    }
    return {{"kind", kind}};
  }
  json::value plan_schema() override { return {{"type", "object"}}; }
  json::value estop(const std::string& /*who*/) override { return health(); }
  json::value reset(const std::string& /*who*/) override { return health(); }
  json::value tokens() override { return json::array{}; }
  json::value create_token(const std::string& name, const std::string& role) override {
    if (name.empty()) throw ApiError::bad_request("name is required", "name");
    return {{"name", name}, {"role", role}, {"token", "secret"}};
  }
  json::value revoke_token(const std::string& name) override {
    if (name != "ci") throw ApiError::not_found("no token '" + name + "'");
    return {{"name", name}, {"revoked", true}};
  }

 private:
  static std::int64_t known(std::int64_t id) {
    if (id > 3) throw ApiError::not_found("experiment " + std::to_string(id) + " does not exist");
    return id;
  }
  static json::value experiment(std::int64_t id, const std::string& who) {
    return {{"id", id}, {"type", "step"}, {"status", "queued"}, {"submitted_by", who}};
  }
};

struct Harness {
  FakeLab lab;
  jointrig::web::Router router;
  boost::asio::ip::address bound = boost::asio::ip::make_address("127.0.0.1");
  std::vector<std::string> host_names{"rig.lab.example"};
  std::vector<std::string> allowed_origins{"https://lab.example"};
  Harness() { jointrig::web::add_api_routes(router, lab); }
};

bool mutating(http::verb v) {
  return v != http::verb::get && v != http::verb::head && v != http::verb::options;
}

jointrig::web::Role role_of(const http::request<http::string_body>& req) {
  const auto it = req.find(http::field::authorization);
  if (it == req.end()) return jointrig::web::Role::none;
  const std::string_view v = it->value();
  if (v == "Bearer viewer-token") return jointrig::web::Role::viewer;
  if (v == "Bearer operator-token") return jointrig::web::Role::operator_;
  if (v == "Bearer admin-token") return jointrig::web::Role::admin;
  return jointrig::web::Role::none;
}

void check_answer(const jointrig::web::Response& out) {
  if (out.status < 100 || out.status > 599) finding("status out of range");
  if (out.content_type != "application/json") return;
  // A streamed answer (the samples) has its body in out.stream: drained as the session would.
  std::string body = out.body;
  if (out.stream) {
    for (bool more = true; more;) {
      std::string part;
      more = out.stream->next(part);
      body += part;
    }
  }
  boost::system::error_code ec;
  const json::value v = json::parse(body, ec);
  if (ec) finding("a JSON answer that is not valid JSON");
  if (out.status >= 400) {
    const auto* e = v.is_object() ? v.as_object().if_contains("error") : nullptr;
    if (e == nullptr || !e->is_object() || !e->as_object().contains("code") ||
        !e->as_object().contains("message")) {
      finding("an error answer without error.code and error.message");
    }
  }
}

// Steps 2 to 5 on a parsed request; returns the answer the session would send.
jointrig::web::Response answer(Harness& h, const http::request<http::string_body>& req,
                               bool has_body) {
  using jointrig::web::error_response;
  const auto host = req.find(http::field::host);
  if (host == req.end()) return error_response(400, "bad_request", "the Host header is required");
  if (!jointrig::web::host_allowed(host->value(), h.bound, h.host_names)) {
    return error_response(421, "misdirected_request",
                          "Host '" + std::string(host->value()) + "' is not a name of this server",
                          "Host");
  }
  if (mutating(req.method())) {
    if (const auto origin = req.find(http::field::origin); origin != req.end()) {
      if (!jointrig::web::origin_allowed(origin->value(), host->value(), h.allowed_origins)) {
        return error_response(403, "forbidden_origin",
                              "Origin '" + std::string(origin->value()) + "' may not", "Origin");
      }
    }
  }
  if (has_body) {
    const auto type = req.find(http::field::content_type);
    if (type == req.end() || !jointrig::web::is_json_media_type(type->value())) {
      return error_response(415, "unsupported_media_type", "not JSON", "Content-Type");
    }
  }
  jointrig::web::Request r;
  try {
    r = jointrig::web::to_request(req);
  } catch (const ApiError& e) {
    return error_response(e.status, e.code, e.what(), e.field);
  }
  r.role = role_of(req);
  r.caller = r.role == jointrig::web::Role::none ? "" : "fuzz";
  if (!r.path.starts_with("/api/")) return error_response(404, "not_found", "not the API");
  try {
    return h.router.dispatch(std::move(r));
  } catch (...) {
    finding("Router::dispatch threw");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Harness harness;
  http::request_parser<http::string_body> parser;
  parser.eager(true);
  parser.body_limit(std::uint64_t{1} << 20);  // ServerOptions::body_limit_bytes
  boost::beast::error_code ec;
  std::size_t used = 0;
  while (used < size && !parser.is_done()) {
    const std::size_t n = parser.put(boost::asio::buffer(data + used, size - used), ec);
    if (ec == http::error::need_more) {
      ec = {};
      if (n == 0) break;  // the rest of a request that never arrives: the read timer's case
    } else if (ec) {
      return 0;  // answered 400/413/431 by the session (HttpSession::answer_read_error)
    }
    used += n;
  }
  // An unfinished request is the read timer's case (the session waits for the rest).
  if (!parser.is_done()) return 0;
  const bool has_body = parser.chunked() || parser.content_length().value_or(0) > 0;
  check_answer(answer(harness, parser.get(), has_body));
  return 0;
}
