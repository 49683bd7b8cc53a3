#include "pointmaml/core/local_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"

namespace pointmaml {
namespace {

constexpr size_t kMaxHeaderBytes = 64 << 10;

const char* reason(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 413:
      return "Payload Too Large";
    default:
      return status >= 500 ? "Internal Server Error" : "Error";
  }
}

bool send_all(int fd, const std::string& data) {
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    sent += static_cast<size_t>(n);
  }
  return true;
}

void respond(int fd, const HttpResponse& r) {
  std::string head =
      cat("HTTP/1.1 ", r.status, " ", reason(r.status), "\r\nContent-Type: ", r.content_type,
          "\r\nContent-Length: ", r.body.size(), "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n");
  send_all(fd, head + r.body);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Reads one request; false (after answering with `error`) when it is malformed or too large.
bool read_request(int fd, int64_t max_body, HttpRequest* req, HttpResponse* error) {
  std::string buf;
  char chunk[65536];
  size_t head_end = std::string::npos;
  while ((head_end = buf.find("\r\n\r\n")) == std::string::npos) {
    if (buf.size() > kMaxHeaderBytes) {
      *error = {400, "text/plain; charset=utf-8", "request headers too large"};
      return false;
    }
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *error = {400, "text/plain; charset=utf-8", "incomplete request"};
      return false;
    }
    buf.append(chunk, static_cast<size_t>(n));
  }
  const std::string head = buf.substr(0, head_end);
  const size_t line_end = head.find("\r\n");
  const std::string line = head.substr(0, line_end);
  const size_t a = line.find(' '), b = line.find(' ', a + 1);
  if (a == std::string::npos || b == std::string::npos) {
    *error = {400, "text/plain; charset=utf-8", "expected a request line 'METHOD PATH HTTP/1.1'"};
    return false;
  }
  req->method = line.substr(0, a);
  req->path = line.substr(a + 1, b - a - 1);
  const size_t q = req->path.find('?');
  if (q != std::string::npos) req->path.resize(q);
  int64_t length = 0;
  size_t pos = line_end == std::string::npos ? head.size() : line_end + 2;
  while (pos < head.size()) {
    size_t e = head.find("\r\n", pos);
    if (e == std::string::npos) e = head.size();
    const std::string h = head.substr(pos, e - pos);
    const size_t colon = h.find(':');
    if (colon != std::string::npos && lower(h.substr(0, colon)) == "content-length") {
      char* end = nullptr;
      const std::string v = h.substr(colon + 1);
      length = std::strtoll(v.c_str(), &end, 10);
      if (length < 0 || end == v.c_str()) {
        *error = {400, "text/plain; charset=utf-8", "bad Content-Length"};
        return false;
      }
    }
    pos = e + 2;
  }
  if (length > max_body) {
    *error = {413, "text/plain; charset=utf-8",
              cat("request body of ", length, " bytes; at most ", max_body, " accepted")};
    return false;
  }
  req->body = buf.substr(head_end + 4);
  while (static_cast<int64_t>(req->body.size()) < length) {
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *error = {400, "text/plain; charset=utf-8", "incomplete request body"};
      return false;
    }
    req->body.append(chunk, static_cast<size_t>(n));
  }
  req->body.resize(static_cast<size_t>(length));
  return true;
}

}  // namespace

LocalServer::LocalServer(const LocalServerOptions& options) : options_(options) {
  PM_CHECK(options.port >= 0 && options.port <= 65535, "serve: expected a port in 0..65535, got ", options.port);
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  PM_CHECK(fd_ >= 0, "serve: cannot create a socket: ", std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only: the page is the user's, not the network's
  addr.sin_port = htons(static_cast<uint16_t>(options.port));
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int err = errno;
    ::close(fd_);
    fail(cat("serve: cannot listen on 127.0.0.1:", options.port, ": ", std::strerror(err),
             err == EADDRINUSE ? "; another program uses that port: pick another (--serve PORT) or 0 for any free one"
                               : ""));
  }
  PM_CHECK(::listen(fd_, 16) == 0, "serve: cannot listen on 127.0.0.1:", options.port, ": ", std::strerror(errno));
  socklen_t len = sizeof addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
}

LocalServer::~LocalServer() {
  if (fd_ >= 0) ::close(fd_);
}

void LocalServer::serve(const std::function<HttpResponse(const HttpRequest&)>& handle,
                        const std::function<bool()>& stop) {
  while (true) {
    const int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) {
      if (errno == EINTR) continue;
      fail(cat("serve: accept failed on 127.0.0.1:", port_, ": ", std::strerror(errno)));
    }
    timeval tv{};
    tv.tv_sec = options_.io_timeout_s;
    ::setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setsockopt(c, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    HttpRequest req;
    HttpResponse res;
    if (read_request(c, options_.max_body_bytes, &req, &res)) {
      try {
        res = handle(req);
      } catch (const std::exception& e) {
        log::warn("serve: {} {}: {}", req.method, req.path, e.what());
        res = {500, "text/plain; charset=utf-8", e.what()};
      }
    }
    respond(c, res);
    ::close(c);
    if (stop()) return;
  }
}

}  // namespace pointmaml
