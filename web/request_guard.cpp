#include "web/request_guard.hpp"

#include <algorithm>
#include <boost/algorithm/string/predicate.hpp>
#include <cctype>

namespace jointrig::web {

namespace ip = boost::asio::ip;

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool all_digits(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

// The host part of a Host header ("h", "h:port", "[v6]", "[v6]:port"), or nullopt if malformed.
std::optional<std::string> host_part(std::string_view host) {
  host = trim(host);
  if (host.empty()) return std::nullopt;
  if (host.front() == '[') {
    const auto close = host.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    const auto rest = host.substr(close + 1);
    if (!rest.empty() && (rest.front() != ':' || !all_digits(rest.substr(1)))) return std::nullopt;
    return lower(host.substr(1, close - 1));
  }
  const auto colon = host.find(':');
  if (colon != std::string_view::npos) {
    if (!all_digits(host.substr(colon + 1))) return std::nullopt;
    host = host.substr(0, colon);
  }
  if (host.empty()) return std::nullopt;
  return lower(host);
}

// "http://h:80" and "http://h" are one origin.
std::string normal_origin(std::string_view origin) {
  std::string o = lower(trim(origin));
  if (!o.empty() && o.back() == '/') o.pop_back();
  if (o.starts_with("http://") && o.ends_with(":80")) o.resize(o.size() - 3);
  return o;
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& security_headers() {
  static const std::vector<std::pair<std::string, std::string>> headers = {
      {"Content-Security-Policy",
       "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
       "frame-ancestors 'none'"},
      {"X-Frame-Options", "DENY"},
      {"X-Content-Type-Options", "nosniff"},
      {"Referrer-Policy", "no-referrer"},
  };
  return headers;
}

bool host_allowed(std::string_view host, const ip::address& bound,
                  const std::vector<std::string>& names) {
  const auto h = host_part(host);
  if (!h) return false;
  boost::system::error_code ec;
  const auto literal = ip::make_address(*h, ec);
  if (!ec) return bound.is_unspecified() || literal == bound;
  if (*h == "localhost" && (bound.is_loopback() || bound.is_unspecified())) return true;
  return std::any_of(names.begin(), names.end(),
                     [&](const std::string& n) { return boost::iequals(n, *h); });
}

bool origin_allowed(std::string_view origin, std::string_view host,
                    const std::vector<std::string>& allowed, bool tls) {
  const std::string o = normal_origin(origin);
  if (o == normal_origin((tls ? "https://" : "http://") + std::string(trim(host)))) return true;
  return std::any_of(allowed.begin(), allowed.end(),
                     [&](const std::string& a) { return normal_origin(a) == o; });
}

bool is_json_media_type(std::string_view content_type) {
  const auto semicolon = content_type.find(';');
  return boost::iequals(trim(content_type.substr(0, semicolon)), "application/json");
}

ConnectionLimiter::Slot ConnectionLimiter::acquire(const ip::address& address) {
  std::string key = address.to_string();
  {
    const std::lock_guard lock(mutex_);
    auto& n = per_address_[key];
    if (total_ >= max_total_ || n >= max_per_address_) {
      if (n == 0) per_address_.erase(key);
      return nullptr;
    }
    ++total_;
    ++n;
  }
  return {static_cast<void*>(this), [this, key = std::move(key)](void*) { release(key); }};
}

void ConnectionLimiter::release(const std::string& key) {
  const std::lock_guard lock(mutex_);
  --total_;
  const auto it = per_address_.find(key);
  if (it != per_address_.end() && --it->second == 0) per_address_.erase(it);
}

std::size_t ConnectionLimiter::open() const {
  const std::lock_guard lock(mutex_);
  return total_;
}

std::string AuthThrottle::key_of(const ip::address& address) {
  if (address.is_v6() && !address.to_v6().is_v4_mapped()) {
    auto bytes = address.to_v6().to_bytes();
    std::fill(bytes.begin() + 8, bytes.end(), 0);  // one /64 is one client
    return ip::address_v6(bytes).to_string();
  }
  if (address.is_v6()) return ip::make_address_v4(ip::v4_mapped, address.to_v6()).to_string();
  return address.to_string();
}

void AuthThrottle::purge(Clock::time_point now) {
  constexpr std::size_t kPurgeAbove = 4096;
  constexpr std::size_t kHardCap = 16384;
  if (entries_.size() < kPurgeAbove) return;
  const auto quiet = options_.window + options_.block_max;
  std::erase_if(entries_, [&](const auto& kv) { return now - kv.second.last_seen > quiet; });
  // Still too many (a spread of addresses): keep the blocked ones only.
  if (entries_.size() >= kHardCap) {
    std::erase_if(entries_, [&](const auto& kv) { return kv.second.blocked_until <= now; });
  }
}

std::optional<std::chrono::seconds> AuthThrottle::blocked(const ip::address& address,
                                                          Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  const auto it = entries_.find(key_of(address));
  if (it == entries_.end() || it->second.blocked_until <= now) return std::nullopt;
  const auto left = std::chrono::ceil<std::chrono::seconds>(it->second.blocked_until - now);
  return std::max(left, std::chrono::seconds(1));
}

std::optional<std::chrono::seconds> AuthThrottle::failed(const ip::address& address,
                                                         Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  purge(now);
  const std::string key = key_of(address);
  auto it = entries_.find(key);
  if (it != entries_.end() && now - it->second.last_seen > options_.window + options_.block_max) {
    entries_.erase(it);  // quiet long enough: start afresh
    it = entries_.end();
  }
  if (it == entries_.end()) {
    it = entries_.emplace(key, Entry{0, now, now, now, options_.block_initial}).first;
  }
  Entry& e = it->second;
  e.last_seen = now;
  if (now - e.window_start > options_.window) {
    e.failures = 0;
    e.window_start = now;
  }
  if (++e.failures < options_.failures_allowed) return std::nullopt;
  const auto block = e.next_block;
  e.blocked_until = now + block;
  e.next_block = std::min(2 * block, options_.block_max);
  e.failures = 0;
  e.window_start = now;
  return block;
}

void AuthThrottle::succeeded(const ip::address& address) {
  const std::lock_guard lock(mutex_);
  entries_.erase(key_of(address));
}

}  // namespace jointrig::web
