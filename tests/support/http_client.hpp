#pragma once
// A small synchronous HTTP/1.1 client for tests over loopback (Boost.Beast).

#include <map>
#include <string>
#include <vector>

namespace jointrig::test {

struct HttpResult {
  unsigned status = 0;
  std::string body;
  std::map<std::string, std::string> headers;
};

/// One request on a fresh connection. `headers` are added as given.
HttpResult http_request(unsigned short port, const std::string& method, const std::string& target,
                        const std::string& body = {},
                        const std::map<std::string, std::string>& headers = {});

/// Opens a WebSocket to `target` and returns the first `count` text messages (or fewer on a
/// timeout of `timeout_ms`).
std::vector<std::string> websocket_read(unsigned short port, const std::string& target, int count,
                                        int timeout_ms = 5000);

}  // namespace jointrig::test
