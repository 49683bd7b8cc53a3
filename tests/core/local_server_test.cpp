// The loopback server `label --serve` uses: answers on 127.0.0.1, bodies by Content-Length,
// handler errors as 500 with the message, and stops when told.
#include "pointmaml/core/local_server.h"

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <thread>

#include "pointmaml/core/check.h"

using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

// One raw HTTP exchange with 127.0.0.1:port: the whole response.
std::string exchange(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return "(no connection)";
  }
  ::send(fd, request.data(), request.size(), 0);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(fd, buf, sizeof buf, 0)) > 0) out.append(buf, static_cast<size_t>(n));
  ::close(fd);
  return out;
}

}  // namespace

TEST(LocalServer, AnswersOnLoopbackUntilStopped) {
  LocalServer server(LocalServerOptions{});
  ASSERT_GT(server.port(), 0);
  int handled = 0;
  std::thread t([&] {
    server.serve(
        [&](const HttpRequest& r) -> HttpResponse {
          ++handled;
          if (r.path == "/fail") fail("handler: expected something, got nothing");
          if (r.method == "POST") return {200, "text/plain", "got " + std::to_string(r.body.size()) + ": " + r.body};
          return {r.path == "/" ? 200 : 404, "text/plain", "path " + r.path};
        },
        [&] { return handled == 4; });
  });
  EXPECT_THAT(exchange(server.port(), "GET /?x=1 HTTP/1.1\r\nHost: x\r\n\r\n"), HasSubstr("HTTP/1.1 200 OK"));
  EXPECT_THAT(exchange(server.port(), "POST /labels HTTP/1.1\r\nContent-Length: 5\r\n\r\nhello"),
              HasSubstr("got 5: hello"));
  EXPECT_THAT(exchange(server.port(), "GET /nope HTTP/1.1\r\n\r\n"), HasSubstr("404 Not Found"));
  const std::string e = exchange(server.port(), "GET /fail HTTP/1.1\r\n\r\n");
  EXPECT_THAT(e, HasSubstr("500 Internal Server Error"));
  EXPECT_THAT(e, HasSubstr("handler: expected something, got nothing"));
  t.join();
  EXPECT_EQ(handled, 4);
}

TEST(LocalServer, RefusesABusyPortSayingSo) {
  LocalServer a(LocalServerOptions{});
  LocalServerOptions o;
  o.port = a.port();
  try {
    LocalServer b(o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot listen on 127.0.0.1:" + std::to_string(a.port())));
    EXPECT_THAT(e.what(), HasSubstr("pick another (--serve PORT)"));
  }
  o.port = 70000;
  EXPECT_THROW(LocalServer{o}, Error);
}
