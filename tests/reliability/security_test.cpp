// Security (issue 9): with --auth-token-file,
//   - every method of every gRPC service (Runs, CaseCatalog, WorkerService), taken from the
//     generated service descriptors so that a method added to the .proto is covered without
//     a list to update, and called generically (unary, server- and client-streaming alike)
//     on the shipped server: without a token and with a wrong one it gets UNAUTHENTICATED;
//     with the exact token it reaches the method (any other status, and not UNIMPLEMENTED);
//   - on ListRuns and on the HTTP API's /api/v1/runs: none, a wrong token, a prefix of the
//     right one or the right one with a suffix, `Basic` or no scheme all get UNAUTHENTICATED
//     (HTTP 401); the right one passes;
//   - neither the token nor the wrong tokens tried ever appear in the server's log, also
//     when a refusal is logged.
// Without a token file the server refuses to listen beyond loopback, on either transport.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <string>

#include "basintwin/v1/calibration.grpc.pb.h"
#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "basintwin/v1/worker.grpc.pb.h"
#include "tests/testing/grpc_methods.hpp"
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
      {"serve", "--data-dir", data.string(), "--grpc-listen", "127.0.0.1:{port}", "--http-listen",
       "127.0.0.1:" + std::to_string(http_port), "--auth-token-file",
       (temp_path() / "token").string()},
      temp_path() / "server.log");
  // The gateway starts after the gRPC port the process waits for: under load its first
  // requests could otherwise find the port closed (status 0).
  ASSERT_TRUE(server.wait_for_log("HTTP gateway on")) << server.log();
  auto stub =
      v1::Runs::NewStub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  const std::vector<std::string> wrong = {"",
                                          "Bearer ",
                                          "Bearer wrong-token-4242",
                                          "Bearer " + kToken.substr(0, kToken.size() - 1),
                                          "Bearer " + kToken + "x",
                                          "Basic " + kToken,
                                          kToken};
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

// The services of the API, from the generated descriptors (a message of each file links
// that file's descriptor in).
std::vector<const google::protobuf::ServiceDescriptor*> api_services() {
  return {v1::ListRunsRequest::descriptor()->file()->FindServiceByName("Runs"),
          v1::ListCasesRequest::descriptor()->file()->FindServiceByName("CaseCatalog"),
          v1::LeaseRunRequest::descriptor()->file()->FindServiceByName("WorkerService"),
          v1::SubmitCalibrationRequest::descriptor()->file()->FindServiceByName("Calibrations")};
}

TEST_F(Security, EveryMethodOfEveryServiceRefusesAMissingOrWrongToken) {
  const auto data = temp_path() / "data";
  std::filesystem::create_directories(data);
  std::ofstream(temp_path() / "token") << kToken << "\n";
  // The shipped server: it serves all four services (the test bed has no catalogue and no
  // calibrations).
  testing::ServerProcess server(
      testing::project_binary("basintwin-server"),
      {"serve", "--data-dir", data.string(), "--grpc-listen", "127.0.0.1:{port}",
       "--auth-token-file", (temp_path() / "token").string()},
      temp_path() / "server.log");
  const auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  constexpr auto kDeadline = std::chrono::milliseconds(10000);
  using Metadata = std::vector<std::pair<std::string, std::string>>;
  int methods = 0, client_streaming = 0, server_streaming = 0;
  for (const auto* service : api_services()) {
    ASSERT_NE(service, nullptr);
    SCOPED_TRACE(service->full_name());
    EXPECT_GT(service->method_count(), 0);
    for (const auto& [what, metadata] :
         {std::pair<std::string, Metadata>{"no token", {}},
          {"a wrong token", {{"authorization", "Bearer wrong-token-4242"}}}}) {
      for (const auto& call : testing::call_every_method(channel, *service, metadata, kDeadline)) {
        EXPECT_EQ(call.status.error_code(), grpc::StatusCode::UNAUTHENTICATED)
            << call.method << " with " << what << ": " << call.status.error_message();
        EXPECT_NE(call.status.error_message().find("authorization"), std::string::npos)
            << call.method << ": " << call.status.error_message();
        EXPECT_EQ(call.responses, 0) << call.method << " answered before refusing";
      }
    }
    // The exact token reaches every method: the refusals above were the token's doing.
    for (const auto& call : testing::call_every_method(
             channel, *service, {{"authorization", "Bearer " + kToken}}, kDeadline)) {
      ++methods;
      client_streaming += call.client_streaming;
      server_streaming += call.server_streaming;
      EXPECT_NE(call.status.error_code(), grpc::StatusCode::UNAUTHENTICATED)
          << call.method << ": " << call.status.error_message();
      EXPECT_NE(call.status.error_code(), grpc::StatusCode::UNIMPLEMENTED)
          << call.method << " is not served";
    }
  }
  // All three kinds were exercised (WatchRun, StreamSeries...; UploadMeasuredRun,
  // UploadChannels).
  EXPECT_GE(server_streaming, 2);
  EXPECT_GE(client_streaming, 2);
  std::cout << "security: " << methods << " methods, " << server_streaming
            << " server-streaming and " << client_streaming
            << " client-streaming, refuse no token and a wrong one\n";
  EXPECT_EQ(server.stop(), 0);
  EXPECT_EQ(server.log().find(kToken.substr(0, 8)), std::string::npos) << server.log();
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
