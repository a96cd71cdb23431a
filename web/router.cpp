#include "web/router.hpp"

#include <algorithm>
#include <boost/json.hpp>
#include <boost/url/params_view.hpp>
#include <boost/url/parse_query.hpp>
#include <boost/url/pct_string_view.hpp>
#include <string_view>

#include "rt_core/core/field_error.hpp"
#include "web/api_error.hpp"
#include "web/json_text.hpp"

namespace jointrig::web {

namespace http = boost::beast::http;
namespace urls = boost::urls;

namespace {

// `s` with every byte that is not part of a well-formed UTF-8 sequence (RFC 3629: no overlong
// forms, no surrogates, nothing above U+10FFFF) replaced by U+FFFD: error messages echo paths,
// names and headers, and the JSON body must stay valid UTF-8.
std::string valid_utf8(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    std::size_t n = 0;
    unsigned char lo = 0x80;
    unsigned char hi = 0xBF;
    if (c < 0x80) {
      n = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      n = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    }
    bool ok = n != 0 && i + n <= s.size();
    for (std::size_t k = 1; ok && k < n; ++k) {
      const unsigned char first_lo = k == 1 ? lo : 0x80;
      const unsigned char first_hi = k == 1 ? hi : 0xBF;
      ok = b(i + k) >= first_lo && b(i + k) <= first_hi;
    }
    if (ok) {
      out.append(s, i, n);
      i += n;
    } else {
      out += "\xEF\xBF\xBD";
      ++i;
    }
  }
  return out;
}

}  // namespace

Response error_response(unsigned status, const std::string& code, const std::string& message,
                        const std::string& field) {
  boost::json::object err{{"code", code}, {"message", valid_utf8(message)}};
  err["field"] =
      field.empty() ? boost::json::value(nullptr) : boost::json::value(valid_utf8(field));
  return Response::json(json_text(boost::json::object{{"error", err}}), status);
}

void Router::add(http::verb method, std::string pattern, Role min_role, Handler handler,
                 std::string summary, Lane lane) {
  routes_.push_back(
      {method, std::move(pattern), min_role, std::move(handler), std::move(summary), lane});
}

Lane Router::lane_of(http::verb method, const std::string& path) const {
  std::map<std::string, std::string> params;
  for (const auto& r : routes_) {
    if (r.method == method && match(r.pattern, path, params)) return r.lane;
  }
  return Lane::work;
}

bool Router::match(const std::string& pattern, const std::string& path,
                   std::map<std::string, std::string>& params) {
  std::size_t i = 0;
  std::size_t j = 0;
  params.clear();
  while (i < pattern.size() && j <= path.size()) {
    if (pattern[i] == '{') {
      const auto close = pattern.find('}', i);
      const std::string name = pattern.substr(i + 1, close - i - 1);
      const auto end = path.find('/', j);
      const std::string value = path.substr(j, end == std::string::npos ? end : end - j);
      if (value.empty()) return false;
      params[name] = value;
      i = close + 1;
      j = end == std::string::npos ? path.size() : end;
    } else {
      if (j >= path.size() || pattern[i] != path[j]) return false;
      ++i;
      ++j;
    }
  }
  return i == pattern.size() && j == path.size();
}

bool Router::matches_path(const std::string& path) const {
  std::map<std::string, std::string> params;
  for (const auto& r : routes_) {
    if (match(r.pattern, path, params)) return true;
  }
  return false;
}

Response Router::dispatch(Request request) const {
  bool path_known = false;
  for (const auto& r : routes_) {
    std::map<std::string, std::string> params;
    if (!match(r.pattern, request.path, params)) continue;
    path_known = true;
    if (r.method != request.method) continue;
    if (request.role < r.min_role) {
      if (request.role == Role::none) {
        Response res = error_response(401, "unauthorized", "a bearer token is required");
        res.headers.emplace_back("WWW-Authenticate", "Bearer");
        return res;
      }
      return error_response(403, "forbidden",
                            std::string("this needs the role ") + role_name(r.min_role) +
                                ", the token has " + role_name(request.role));
    }
    request.params = std::move(params);
    try {
      return r.handler(request);
    } catch (const ApiError& e) {
      return error_response(e.status, e.code, e.what(), e.field);
    } catch (const FieldError& e) {
      return error_response(400, "bad_request", e.what(), e.field());
    } catch (const std::invalid_argument& e) {
      return error_response(400, "bad_request", e.what());
    } catch (const std::exception& e) {
      return error_response(500, "internal", e.what());
    }
  }
  if (path_known) {
    return error_response(
        405, "method_not_allowed",
        std::string(http::to_string(request.method)) + " is not allowed on " + request.path);
  }
  return error_response(404, "not_found", "no such resource: " + request.path);
}

std::optional<std::string> percent_decode(const std::string& s, bool plus_is_space) {
  const auto pct = urls::make_pct_string_view(s);
  if (!pct) return std::nullopt;
  return pct->decode(urls::encoding_opts(plus_is_space));
}

namespace {

// The parameter of a query that Boost.URL refuses: the first that it refuses on its own, named
// by its key (decoded if the key's escapes are valid).
std::string bad_parameter(std::string_view query) {
  while (!query.empty()) {
    const std::string_view part = query.substr(0, query.find('&'));
    query.remove_prefix(std::min(query.size(), part.size() + 1));
    if (urls::parse_query(part)) continue;
    const std::string_view key = part.substr(0, part.find('='));
    const auto k = urls::make_pct_string_view(key);
    return k ? k->decode(urls::encoding_opts(true)) : std::string(key);
  }
  return {};
}

}  // namespace

std::map<std::string, std::string> parse_query(const std::string& query) {
  if (!urls::parse_query(query)) {
    const std::string name = bad_parameter(query);
    throw ApiError::bad_request("query parameter '" + name + "' is not valid percent-encoding",
                                name.empty() ? "query" : name);
  }
  // application/x-www-form-urlencoded: '+' is a space. (The query is valid: this cannot throw.)
  const urls::params_view params(query, urls::encoding_opts(true));
  std::map<std::string, std::string> out;
  for (const urls::param& p : params) {
    if (p.key.empty()) continue;  // "a=1&&b=2"
    if (!out.emplace(p.key, p.value).second) {
      throw ApiError::bad_request("query parameter '" + p.key + "' is given more than once", p.key);
    }
  }
  return out;
}

}  // namespace jointrig::web
