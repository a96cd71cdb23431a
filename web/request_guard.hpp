#pragma once
// The checks a request passes before its body is read, and the per-address state behind them:
// the Host and Origin rules (DNS rebinding, cross-site requests), the JSON media type of bodies,
// the connection caps and the back-off after failed authentications. All thread-safe; none of
// it is reachable from the tick.

#include <boost/asio/ip/address.hpp>
#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace jointrig::web {

/// The security headers sent with every answer, as (name, value).
const std::vector<std::pair<std::string, std::string>>& security_headers();

/// True if the Host header names this server: an IP literal equal to `bound` (any IP literal
/// when `bound` is unspecified), "localhost" when `bound` is loopback or unspecified, or one of
/// `names` (case-insensitive). A port, if present, is not checked.
bool host_allowed(std::string_view host, const boost::asio::ip::address& bound,
                  const std::vector<std::string>& names);

/// True if `origin` is the server's own ("http://" + host header, "https://" when `tls`) or one
/// of `allowed` (case-insensitive, a trailing "/" ignored).
bool origin_allowed(std::string_view origin, std::string_view host,
                    const std::vector<std::string>& allowed, bool tls = false);

/// True for "application/json", with or without parameters ("; charset=utf-8").
bool is_json_media_type(std::string_view content_type);

/// Counts open connections in total and per client address.
class ConnectionLimiter {
 public:
  ConnectionLimiter(std::size_t max_total, std::size_t max_per_address)
      : max_total_(max_total), max_per_address_(max_per_address) {}

  /// One open connection; released when the last copy is destroyed.
  using Slot = std::shared_ptr<void>;
  /// A slot for a connection from `address`, or nullptr when a cap is reached.
  Slot acquire(const boost::asio::ip::address& address);
  [[nodiscard]] std::size_t open() const;

 private:
  void release(const std::string& key);

  std::size_t max_total_;
  std::size_t max_per_address_;
  mutable std::mutex mutex_;
  std::size_t total_ = 0;
  std::unordered_map<std::string, std::size_t> per_address_;
};

/// Failed authentications per client address (IPv6 by /64): after `failures_allowed` failures
/// within `window`, the address is blocked for `block_initial`, and each further block of the
/// same address doubles, up to `block_max`. The state of an address is forgotten once it has
/// been quiet for window + block_max.
class AuthThrottle {
 public:
  using Clock = std::chrono::steady_clock;
  struct Options {
    unsigned failures_allowed = 10;
    std::chrono::seconds window{60};
    std::chrono::seconds block_initial{1};
    std::chrono::seconds block_max{300};
  };
  explicit AuthThrottle(Options options) : options_(options) {}

  /// While `address` is blocked: the whole seconds until it may try again (at least 1).
  std::optional<std::chrono::seconds> blocked(const boost::asio::ip::address& address,
                                              Clock::time_point now);
  /// Counts a failure; returns the block it starts, if it starts one.
  std::optional<std::chrono::seconds> failed(const boost::asio::ip::address& address,
                                             Clock::time_point now);
  /// A successful authentication: the address's failures are forgotten.
  void succeeded(const boost::asio::ip::address& address);

 private:
  struct Entry {
    unsigned failures = 0;
    Clock::time_point window_start;
    Clock::time_point blocked_until;
    Clock::time_point last_seen;
    std::chrono::seconds next_block{0};
  };
  static std::string key_of(const boost::asio::ip::address& address);
  void purge(Clock::time_point now);

  Options options_;
  std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace jointrig::web
