#pragma once
// A small synchronous HTTP/1.1 client of the daemon's REST API: Boost.Beast's client side over
// plain TCP, or TLS (Asio SSL) when the URL is https. The peer's certificate is verified by
// default (the system's CAs, or --ca FILE; the host name or IP literal of the URL must match);
// `insecure` turns verification off. One connection per request (Connection: close): a client
// makes a handful of requests, and a fresh connection is what survives a daemon restart between
// two of them. Every read, write and connect has its own timeout, so a wedged daemon cannot hang
// the caller; a download's timeout restarts with every chunk that arrives.
//
// Used by the `jointrig` client verbs (submit, status, queue, cancel, abort, fetch, estop).

#include <chrono>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

namespace jointrig::client {

/// Where the daemon is, from its URL.
struct Endpoint {
  std::string url;          ///< as given, for messages
  bool tls = false;         ///< https
  std::string host;         ///< host name or IP literal (IPv6 without brackets)
  std::string port;         ///< explicit, or 80 / 443
  std::string host_header;  ///< the URL's authority without user info, for the Host header
  std::string base_path;    ///< the URL's path without a trailing '/', usually ""
};

/// Parses "http://host[:port][/prefix]" or "https://...". Throws FieldError naming `field`
/// ("--url") for another scheme, a missing host, a bad port, user info, a query or a fragment.
Endpoint parse_endpoint(const std::string& url, const std::string& field = "--url");

struct ClientOptions {
  std::string url = "http://127.0.0.1:8080";
  std::string token;      ///< bearer token; empty: no Authorization header
  bool insecure = false;  ///< https: do not verify the peer's certificate
  std::string ca_file;    ///< https: trust the CAs in this PEM file instead of the system's
  std::chrono::milliseconds timeout{std::chrono::seconds(30)};  ///< per connect, read or write
};

/// An answer, whatever its status.
struct HttpReply {
  unsigned status = 0;
  std::string content_type;
  std::string body;  ///< empty when download() wrote it to its file
  std::map<std::string, std::string> headers;
};

/// No answer from the daemon: the name did not resolve, the connection was refused or timed
/// out, the TLS handshake or the peer's verification failed, the connection broke. what() says
/// which and names the URL.
class Unreachable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class HttpClient {
 public:
  /// Throws FieldError ("--url", "--ca") for a bad URL or an unreadable CA file.
  explicit HttpClient(ClientOptions options);

  [[nodiscard]] const Endpoint& endpoint() const { return endpoint_; }

  /// GET `target` (a path under the URL's base path, with its query). Throws Unreachable.
  HttpReply get(const std::string& target);
  /// POST `target` with a JSON body (Content-Type: application/json), or none when empty.
  HttpReply post(const std::string& target, const std::string& json_body = {});
  /// GET `target`; a 200's body goes to `file` as it arrives (any size; the file is created or
  /// truncated, and removed again when the transfer breaks), any other status's body into the
  /// reply. Throws Unreachable, or std::runtime_error when `file` cannot be written.
  HttpReply download(const std::string& target, const std::filesystem::path& file);

 private:
  HttpReply exchange(const std::string& method, const std::string& target, const std::string& body,
                     const std::filesystem::path* file);

  ClientOptions options_;
  Endpoint endpoint_;
};

}  // namespace jointrig::client
