// Security (issue 9): with --auth-token-file, every gRPC call and every HTTP request needs the
// exact bearer token: none, a wrong one, a prefix of the right one or the right one with a
// suffix all get UNAUTHENTICATED (HTTP 401); the right one passes. Neither the token nor the
// wrong tokens tried ever appear in the server's log, also when a refusal is logged. Without a
// token file the server refuses to listen beyond loopback, on either transport.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

namespace v1 = basintwin::v1;
using namespace std::chrono_literals;

const std::string kToken = "t0k3n-5ecret-Zq81x";

// One HTTP/1.1 request on a fresh connection; returns the status line's code (0 on failure).
int http_status(int port, const std::string& path, const std::string& authorization) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return 0;
  }
  std::string request = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  if (!authorization.empty()) request += "Authorization: " + authorization + "\r\n";
  request += "\r\n";
  ::send(fd, request.data(), request.size(), 0);
  char buf[64] = {};
  const auto got = ::recv(fd, buf, sizeof buf - 1, 0);
  ::close(fd);
  if (got < 12) return 0;
  return std::stoi(std::string(buf + 9, 3));  // "HTTP/1.1 200"
}

class Security : public testing::TempDirTest {};

TEST_F(Security, EveryCallNeedsTheExactTokenAndNoTokenIsLogged) {
  const auto data = temp_path() / "data";
  std::filesystem::create_directories(data);
  std::ofstream(temp_path() / "token") << kToken << "\n";
  const int http_port = testing::free_loopback_port();
  testing::ServerProcess server(
      testing::project_binary("basintwin-server-testbed"),
      {"serve", "--data-dir", data.string(), "--grpc-listen", "127.0.0.1:{port}",
       "--http-listen", "127.0.0.1:" + std::to_string(http_port), "--auth-token-file",
       (temp_path() / "token").string()},
      temp_path() / "server.log");
  auto stub = v1::Runs::NewStub(
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  const std::vector<std::string> wrong = {"", "Bearer ", "Bearer wrong-token-4242",
                                          "Bearer " + kToken.substr(0, kToken.size() - 1),
                                          "Bearer " + kToken + "x", "Basic " + kToken, kToken};
  for (const auto& header : wrong) {
    SCOPED_TRACE("authorization: '" + header + "'");
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 20s);
    if (!header.empty()) context.AddMetadata("authorization", header);
    v1::ListRunsResponse response;
    EXPECT_EQ(stub->ListRuns(&context, v1::ListRunsRequest{}, &response).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(http_status(http_port, "/api/v1/runs", header), 401);
  }
  {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 20s);
    context.AddMetadata("authorization", "Bearer " + kToken);
    v1::ListRunsResponse response;
    EXPECT_TRUE(stub->ListRuns(&context, v1::ListRunsRequest{}, &response).ok());
    EXPECT_EQ(http_status(http_port, "/api/v1/runs", "Bearer " + kToken), 200);
  }
  EXPECT_EQ(server.stop(), 0);
  const std::string log = server.log();
  EXPECT_FALSE(log.empty());
  EXPECT_EQ(log.find(kToken.substr(0, 8)), std::string::npos) << log;  // nor any part of it
  EXPECT_EQ(log.find("wrong-token-4242"), std::string::npos) << log;
}

TEST_F(Security, WithoutATokenFileOnlyLoopbackIsServed) {
  const auto data = temp_path() / "data";
  for (const std::vector<std::string>& listen :
       {std::vector<std::string>{"--grpc-listen", "0.0.0.0:0"},
        std::vector<std::string>{"--grpc-listen", "127.0.0.1:0", "--http-listen", "0.0.0.0:0"}}) {
    std::vector<std::string> args{"serve", "--data-dir", data.string()};
    args.insert(args.end(), listen.begin(), listen.end());
    const auto refused =
        testing::run_process(testing::project_binary("basintwin-server-testbed"), args);
    EXPECT_NE(refused.exit_code, 0) << listen.back();
    EXPECT_NE(refused.err.find("--auth-token-file"), std::string::npos) << refused.err;
  }
}

}  // namespace
}  // namespace basintwin
