#pragma once
// Routes requests to handlers by method and path pattern ("/api/v1/experiments/{id}"), checks
// the caller's role, and turns ApiError (and anything else) into the JSON error body.
// Handlers run on the server's Asio threads, never on the real-time thread.

#include <boost/beast/http/verb.hpp>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "web/auth.hpp"

namespace jointrig::web {

struct Request {
  boost::beast::http::verb method = boost::beast::http::verb::get;
  std::string target;  ///< as received, with query
  std::string path;    ///< decoded path without query
  std::map<std::string, std::string> query;
  std::map<std::string, std::string> params;  ///< from {name} segments of the route
  std::string body;
  std::string content_type;
  std::string accept;
  Role role = Role::none;  ///< of the authenticated caller
  std::string caller;      ///< token name of the caller, for "submitted_by"
};

/// A response body produced a part at a time and sent with chunked transfer encoding as the
/// client reads it (a large download never sits whole in memory).
class BodyStream {
 public:
  virtual ~BodyStream() = default;
  /// Appends the next part of the body to `out`; false once the body is complete (`out` may
  /// hold a last part). Runs on a work thread, one call at a time. An exception cuts the
  /// connection, so that a client never takes a partial body for a complete one.
  virtual bool next(std::string& out) = 0;
};

struct Response {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  std::shared_ptr<BodyStream> stream = nullptr;  ///< if set, the body (`body` is ignored)

  static Response json(std::string body, unsigned status = 200) {
    return {status, "application/json", std::move(body), {}};
  }
};

/// Builds the JSON error body of DESIGN.md.
Response error_response(unsigned status, const std::string& code, const std::string& message,
                        const std::string& field = {});

using Handler = std::function<Response(const Request&)>;

/// Where a route's handler runs (web/server.hpp). The I/O threads only read, screen and route.
enum class Lane {
  work,      ///< the general worker threads (everything not named below)
  estop,     ///< the e-stop alone: a thread that nothing else occupies, not even health or abort
  urgent,    ///< abort and health: a thread of their own, apart from the work threads
  analysis,  ///< the bounded analysis pool: 503 with Retry-After when every slot is taken
};

class Router {
 public:
  struct Route {
    boost::beast::http::verb method;
    std::string pattern;
    Role min_role;
    Handler handler;
    std::string summary;
    Lane lane = Lane::work;
  };

  /// Registers a handler; `min_role` is the least role that may call it (Role::none: public).
  void add(boost::beast::http::verb method, std::string pattern, Role min_role, Handler handler,
           std::string summary = {}, Lane lane = Lane::work);

  /// Finds the route, checks the role (401 without credentials, 403 with too few rights), runs
  /// the handler and converts exceptions into error responses. Never throws.
  [[nodiscard]] Response dispatch(Request request) const;

  [[nodiscard]] const std::vector<Route>& routes() const { return routes_; }
  /// True if some route matches the path (for any method).
  [[nodiscard]] bool matches_path(const std::string& path) const;
  /// The lane of the route that `dispatch` would run for this method and path (Lane::work when
  /// none matches: dispatch then answers 404 or 405 at once).
  [[nodiscard]] Lane lane_of(boost::beast::http::verb method, const std::string& path) const;

 private:
  static bool match(const std::string& pattern, const std::string& path,
                    std::map<std::string, std::string>& params);
  std::vector<Route> routes_;
};

/// Decodes a query ("a=1&b=x%20y+z", application/x-www-form-urlencoded) with Boost.URL into a
/// map; empty keys are skipped. Throws ApiError (400) naming the parameter whose key or value is
/// not valid percent-encoding, or that is given more than once.
std::map<std::string, std::string> parse_query(const std::string& query);
/// Percent-decodes a path or query component with Boost.URL; nullopt on malformed input.
std::optional<std::string> percent_decode(const std::string& s, bool plus_is_space);

}  // namespace jointrig::web
