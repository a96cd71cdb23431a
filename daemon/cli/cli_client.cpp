#include "daemon/cli/cli_client.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "daemon/cli/cli.hpp"

namespace jointrig::cli {

namespace json = boost::json;

namespace {

struct ErrorBody {
  std::string code;
  std::string message;
  std::string field;
};

// The daemon's {"error": {"code", "message", "field"}}, or the raw text of another body.
ErrorBody error_body(const client::HttpReply& reply) {
  ErrorBody e;
  boost::system::error_code ec;
  const json::value v = json::parse(reply.body, ec);
  const json::object* error = nullptr;
  if (!ec && v.is_object()) {
    if (const auto* p = v.as_object().if_contains("error"); p != nullptr && p->is_object()) {
      error = &p->as_object();
    }
  }
  if (error == nullptr) {
    e.message = reply.body.substr(0, 200);
    return e;
  }
  const auto text = [&](const char* key) {
    const auto* p = error->if_contains(key);
    return p != nullptr && p->is_string() ? std::string(p->as_string()) : std::string();
  };
  e.code = text("code");
  e.message = text("message");
  e.field = text("field");
  return e;
}

std::string retry_after(const client::HttpReply& reply) {
  const auto it = reply.headers.find("Retry-After");
  return it == reply.headers.end() ? std::string() : " (retry after " + it->second + " s)";
}

[[noreturn]] void refuse(const client::HttpReply& reply, const std::string& context,
                         const std::string& not_found_field) {
  ErrorBody e = error_body(reply);
  const std::string status = std::to_string(reply.status);
  const std::string detail = e.message.empty() ? std::string() : ": " + e.message;
  if (reply.status == 400) {
    throw FieldError(e.field, context + ": the daemon rejected it (400)" + detail);
  }
  if (reply.status == 404) {
    throw FieldError(not_found_field, context + ": not found (404)" + detail);
  }
  std::string what;
  switch (reply.status) {
    case 401:
      what = "the daemon wants a valid token (401" + detail +
             "); give one with --token or JOINTRIG_TOKEN (`jointrigd token create` on its host)";
      break;
    case 403:
      what = "the daemon refused: the token may not do this (403" + detail + ")";
      break;
    case 409:
      what = "the daemon refused: the state does not allow it (409" + detail + ")";
      break;
    case 429:
      what = "the daemon refused: too many failed tokens from this address (429" + detail + ")" +
             retry_after(reply);
      break;
    case 503:
      what = "the daemon is busy or unavailable (503" + detail + ")" + retry_after(reply);
      break;
    default:
      what = reply.status >= 500 ? "the daemon failed (" + status + detail + ")"
                                 : "the daemon refused (" + status + detail + ")";
  }
  if (e.code.empty()) e.code = "http_" + status;
  throw Refused(reply.status, e.code, context + ": " + what, e.field);
}

void print_error(bool json, const std::string& code, const std::string& message,
                 const std::string& field, const json::value& status) {
  if (json) {
    print_json({{"error",
                 {{"code", code},
                  {"message", message},
                  {"field", field.empty() ? json::value(nullptr) : json::value(field)},
                  {"status", status}}}});
  } else {
    std::cerr << "jointrig: " << message << "\n";
  }
}

}  // namespace

Refused::Refused(unsigned status, std::string code, const std::string& message, std::string field)
    : std::runtime_error(message),
      status_(status),
      code_(std::move(code)),
      field_(std::move(field)) {}

void add_client_options(CLI::App& cmd, ClientArgs& args) {
  cmd.add_option("--url", args.url, "The daemon's URL (http or https)")
      ->envname("JOINTRIG_URL")
      ->capture_default_str();
  cmd.add_option("--token", args.token, "Bearer token")->envname("JOINTRIG_TOKEN");
  cmd.add_option("--ca", args.ca, "https: trust the CAs in this PEM file");
  cmd.add_flag("--insecure", args.insecure, "https: do not verify the daemon's certificate");
  cmd.add_option("--timeout", args.timeout_s, "Seconds per connect, read or write")
      ->capture_default_str();
}

client::HttpClient make_client(const ClientArgs& args) {
  if (!std::isfinite(args.timeout_s) || args.timeout_s <= 0.0 || args.timeout_s > 86400.0) {
    throw BadInput("--timeout", "must be in (0, 86400] seconds");
  }
  client::ClientOptions o;
  o.url = args.url;
  o.token = args.token;
  o.ca_file = args.ca;
  o.insecure = args.insecure;
  o.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(args.timeout_s * 1e3)));
  return client::HttpClient(o);
}

json::value expect_json(const client::HttpReply& reply, const std::string& context,
                        const std::string& not_found_field) {
  expect_ok(reply, context, not_found_field);
  boost::system::error_code ec;
  json::value v = json::parse(reply.body, ec);
  if (ec) {
    throw Refused(reply.status, "not_json",
                  context + ": the answer is not JSON (is a jointrigd at this URL?)", "");
  }
  return v;
}

void expect_ok(const client::HttpReply& reply, const std::string& context,
               const std::string& not_found_field) {
  if (reply.status < 200 || reply.status >= 300) refuse(reply, context, not_found_field);
}

std::int64_t parse_id(const std::string& text, const std::string& field) {
  std::int64_t id = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (ec != std::errc() || p != text.data() + text.size() || id <= 0) {
    throw BadInput(field, "an experiment id is a positive integer, got '" + text + "'");
  }
  return id;
}

int report(bool json, const client::Unreachable& e) {
  print_error(json, "unreachable", e.what(), "", nullptr);
  return kExitUnreachable;
}

int report(bool json, const Refused& e) {
  print_error(json, e.code(), e.what(), e.field(), e.status());
  return kExitRefused;
}

int exit_for_experiment(const json::object& e) {
  const auto* status = e.if_contains("status");
  if (status == nullptr || !status->is_string() || status->as_string() != "completed") {
    return kExitFailed;
  }
  if (const auto* v = e.if_contains("verdict"); v != nullptr && v->is_object()) {
    const auto* passed = v->as_object().if_contains("passed");
    if (passed == nullptr || !passed->is_bool() || !passed->as_bool()) return kExitFailed;
  }
  return kExitOk;
}

std::string display(const json::value* v) {
  if (v == nullptr || v->is_null()) return "-";
  if (v->is_string()) return std::string(v->as_string());
  if (v->is_double()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v->get_double());
    return buf;
  }
  return json::serialize(*v);
}

std::string experiment_line(const json::object& e) {
  std::string line = "#" + display(e.if_contains("id")) + " " + display(e.if_contains("type"));
  if (const auto* plan = e.if_contains("plan"); plan != nullptr && plan->is_object()) {
    if (const auto* c = plan->as_object().if_contains("controller");
        c != nullptr && c->is_object()) {
      line += " (" + display(c->as_object().if_contains("type")) + ")";
    }
  }
  return line + ": " + display(e.if_contains("status"));
}

}  // namespace jointrig::cli
