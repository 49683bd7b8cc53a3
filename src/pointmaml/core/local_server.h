#pragma once
// A minimal HTTP/1.1 server for pages a command serves to the user's own browser (`label --serve`):
// bound to 127.0.0.1 only (never reachable from another machine), one request per connection, one
// connection at a time, request bodies up to a bound. Not a general web server.
#include <cstdint>
#include <functional>
#include <string>

namespace pointmaml {

struct HttpRequest {
  std::string method;  // "GET", "POST", ...
  std::string path;    // without the query string
  std::string body;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

struct LocalServerOptions {
  int port = 0;                          // 0: any free port (see LocalServer::port)
  int64_t max_body_bytes = 512ll << 20;  // larger requests get 413
  int io_timeout_s = 30;                 // a client that stalls longer is dropped
};

class LocalServer {
 public:
  /// Binds 127.0.0.1:port and listens; Error saying why (port in use: which, and the fix).
  explicit LocalServer(const LocalServerOptions& options);
  ~LocalServer();
  LocalServer(const LocalServer&) = delete;
  LocalServer& operator=(const LocalServer&) = delete;

  int port() const { return port_; }

  /// Answers requests with `handle` until `stop()` returns true after a request (checked after
  /// each one). An exception from `handle` becomes a 500 with its message; a malformed request a
  /// 400.
  void serve(const std::function<HttpResponse(const HttpRequest&)>& handle, const std::function<bool()>& stop);

 private:
  LocalServerOptions options_;
  int fd_ = -1;
  int port_ = 0;
};

}  // namespace pointmaml
