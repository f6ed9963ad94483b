// The HTTP/JSON gateway of the real serve command (basintwin-server-testbed: the same serve
// code over the deterministic sine engine of server/core/test_doubles.hpp), with gRPC on
// the side: a pair submitted over HTTP runs to completion, and its run, series and
// decomposition over HTTP equal what gRPC returns for the same ids (compared field by field
// in protobuf's JSON mapping); errors carry their HTTP status and a JSON body naming the
// field; the event stream delivers updates of the submitted run; the bearer token rule.
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using nlohmann::json;

// A loaded 2-core machine can be slow; every wait is on an event, this only bounds it.
constexpr auto kWaitLimit = 60s;

struct HttpReply {
  int status = 0;
  std::string body;
  std::string content_type;
  json parsed() const { return json::parse(body); }
};

// One request on a fresh connection (Beast's synchronous client).
HttpReply request(int port, http::verb method, const std::string& target,
                  const std::string& body = "", const std::string& authorization = "") {
  asio::io_context io;
  asio::ip::tcp::socket socket(io);
  socket.connect({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
  http::request<http::string_body> req{method, target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!authorization.empty()) req.set(http::field::authorization, authorization);
  if (method == http::verb::post) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.prepare_payload();
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  beast::error_code ignored;
  socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  return {static_cast<int>(res.result_int()), res.body(),
          std::string(res[http::field::content_type])};
}

std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string out;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(message, &out, options).ok());
  return out;
}

// Every field of both objects, one expectation each, so a difference names its field.
void expect_same_fields(const json& over_http, const json& over_grpc, const std::string& what) {
  ASSERT_TRUE(over_http.is_object()) << what << ": " << over_http.dump();
  ASSERT_TRUE(over_grpc.is_object()) << what << ": " << over_grpc.dump();
  for (const auto& [key, value] : over_grpc.items()) {
    ASSERT_TRUE(over_http.contains(key)) << what << "." << key << " missing over HTTP";
    EXPECT_EQ(over_http.at(key), value) << what << "." << key;
  }
  for (const auto& [key, value] : over_http.items()) {
    EXPECT_TRUE(over_grpc.contains(key)) << what << "." << key << " only over HTTP";
  }
}

std::string sine_spec(double amplitude) {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":2.0,"dt":0.01})";
}

class ServerHttpTest : public testing::TempDirTest {
 protected:
  // The test bed with gRPC on a free port and HTTP on the port ServerProcess waits for
  // (HTTP starts after gRPC, so both are up once it accepts).
  std::unique_ptr<testing::ServerProcess> start(std::vector<std::string> extra = {}) {
    grpc_port_ = testing::free_loopback_port();
    std::vector<std::string> args{"serve",
                                  "--data-dir",
                                  (temp_path() / "data").string(),
                                  "--grpc-listen",
                                  "127.0.0.1:" + std::to_string(grpc_port_),
                                  "--http-listen",
                                  "127.0.0.1:{port}",
                                  "--grace",
                                  "0.5"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto server = std::make_unique<testing::ServerProcess>(
        testing::project_binary("basintwin-server-testbed"), args, temp_path() / "server.log");
    http_port_ = server->port();
    return server;
  }
  std::unique_ptr<v1::Runs::Stub> grpc_stub() const {
    return v1::Runs::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(grpc_port_),
                                                 grpc::InsecureChannelCredentials()));
  }
  HttpReply get(const std::string& target) const {
    return request(http_port_, http::verb::get, target);
  }
  HttpReply post(const std::string& target, const std::string& body) const {
    return request(http_port_, http::verb::post, target, body);
  }
  static void set_deadline(grpc::ClientContext& context) {
    context.set_deadline(std::chrono::system_clock::now() + kWaitLimit);
  }

  int grpc_port_ = 0;
  int http_port_ = 0;
};

// Reads the event stream of run_id until an event of that run arrives (or kWaitLimit);
// returns what was read.
std::string read_events_until_run(int port, const std::string& run_id) {
  asio::io_context io;
  asio::ip::tcp::socket socket(io);
  socket.connect({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
  // Blocking reads give up after a second, so the loop below can honour kWaitLimit.
  timeval timeout{1, 0};
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  const std::string head = "GET /api/v1/events?run=" + run_id +
                           " HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n";
  asio::write(socket, asio::buffer(head));
  std::string text;
  const std::string wanted = "\"id\":\"" + run_id + "\"";
  const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
  while (std::chrono::steady_clock::now() < give_up) {
    char chunk[4096];
    const ssize_t got = ::recv(socket.native_handle(), chunk, sizeof(chunk), 0);
    if (got == 0) break;
    if (got > 0) text.append(chunk, static_cast<std::size_t>(got));
    const auto event = text.find("event: run\ndata: ");
    if (event != std::string::npos && text.find(wanted, event) != std::string::npos &&
        text.find("\n\n", event) != std::string::npos) {
      break;
    }
  }
  return text;
}

TEST_F(ServerHttpTest, APairSubmittedOverHttpReadsTheSameOverHttpAndGrpc) {
  auto server = start({"--workers", "1"});
  const HttpReply submitted =
      post("/api/v1/pairs", json{{"baseSpecsJson", {sine_spec(0.2)}}, {"label", "http"}}.dump());
  ASSERT_EQ(submitted.status, 200) << submitted.body;
  EXPECT_EQ(submitted.content_type, "application/json");
  const json submission = submitted.parsed();
  ASSERT_EQ(submission.at("runs").size(), 2u) << submitted.body;
  // int64 fields are strings in protobuf's JSON mapping.
  const std::string batch_id = submission.at("batch").at("id");
  const std::string run_id = submission.at("runs").at(0).at("id");

  // The event stream: the watch hub sends the current record at once, then every change.
  const std::string events = read_events_until_run(http_port_, run_id);
  EXPECT_NE(events.find("Content-Type: text/event-stream"), std::string::npos) << events;
  const auto event = events.find("event: run\ndata: ");
  ASSERT_NE(event, std::string::npos) << events;
  const auto data_end = events.find("\n\n", event);
  ASSERT_NE(data_end, std::string::npos) << events;
  const json streamed = json::parse(events.substr(event + 17, data_end - event - 17));
  EXPECT_EQ(streamed.at("id"), run_id);
  EXPECT_EQ(streamed.at("batchId"), batch_id);

  // Poll the batch over HTTP until it has SUCCEEDED and its decomposition is stored.
  const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
  HttpReply decomposition;
  while (std::chrono::steady_clock::now() < give_up) {
    const HttpReply batch = get("/api/v1/batches/" + batch_id);
    ASSERT_EQ(batch.status, 200) << batch.body;
    const std::string state = batch.parsed().at("state");
    ASSERT_TRUE(state == "RUN_STATE_QUEUED" || state == "RUN_STATE_RUNNING" ||
                state == "RUN_STATE_SUCCEEDED")
        << batch.body;
    if (state == "RUN_STATE_SUCCEEDED") {
      decomposition = get("/api/v1/batches/" + batch_id + "/decomposition?group=0");
      if (decomposition.status == 200) break;
      EXPECT_EQ(decomposition.status, 409) << decomposition.body;  // not computed yet
    }
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(decomposition.status, 200) << decomposition.body << server->log();

  auto stub = grpc_stub();
  {  // GET run over HTTP == GetRun over gRPC.
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetRunRequest grpc_request;
    grpc_request.set_run_id(std::stoll(run_id));
    v1::Run run;
    ASSERT_TRUE(stub->GetRun(&context, grpc_request, &run).ok());
    const HttpReply over_http = get("/api/v1/runs/" + run_id);
    ASSERT_EQ(over_http.status, 200) << over_http.body;
    EXPECT_EQ(over_http.parsed().at("state"), "RUN_STATE_SUCCEEDED");
    expect_same_fields(over_http.parsed(), json::parse(to_json(run)), "run");
  }
  {  // The decomposition over HTTP == GetDecomposition over gRPC.
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetDecompositionRequest grpc_request;
    grpc_request.set_batch_id(std::stoll(batch_id));
    v1::Decomposition over_grpc;
    ASSERT_TRUE(stub->GetDecomposition(&context, grpc_request, &over_grpc).ok());
    expect_same_fields(decomposition.parsed(), json::parse(to_json(over_grpc)), "decomposition");
  }
  {  // A decimated window of the series over HTTP == StreamSeries over gRPC, sample for sample.
    grpc::ClientContext context;
    set_deadline(context);
    v1::StreamSeriesRequest grpc_request;
    grpc_request.set_run_id(std::stoll(run_id));
    grpc_request.mutable_selection()->set_start_time_s(0.5);
    grpc_request.mutable_selection()->set_end_time_s(1.5);
    grpc_request.mutable_selection()->set_decimation(3);
    auto reader = stub->StreamSeries(&context, grpc_request);
    std::map<std::string, std::vector<double>> over_grpc;
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk)) {
      auto& values = over_grpc[chunk.channel()];
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    }
    ASSERT_TRUE(reader->Finish().ok());
    ASSERT_FALSE(over_grpc.empty());

    const HttpReply series = get("/api/v1/runs/" + run_id + "/series?from=0.5&to=1.5&decimation=3");
    ASSERT_EQ(series.status, 200) << series.body;
    const json parsed = series.parsed();
    const json& list = parsed.at("series");
    ASSERT_EQ(list.size(), over_grpc.size()) << series.body;
    for (const auto& channel : list) {
      const std::string name = channel.at("channel");
      ASSERT_EQ(over_grpc.count(name), 1u) << name;
      // Both transports print float64 in shortest round-trip form: exact equality.
      EXPECT_EQ(channel.at("values").get<std::vector<double>>(), over_grpc[name]) << name;
    }
    // One channel by name.
    const std::string first = list.at(0).at("channel");
    const HttpReply one = get("/api/v1/runs/" + run_id + "/series?channels=" + first);
    ASSERT_EQ(one.status, 200) << one.body;
    EXPECT_EQ(one.parsed().at("series").size(), 1u);
  }
  {  // The run appears in the filtered list.
    const HttpReply listed = get("/api/v1/runs?batch=" + batch_id + "&state=succeeded");
    ASSERT_EQ(listed.status, 200) << listed.body;
    EXPECT_EQ(listed.parsed().at("runs").size(), 2u) << listed.body;
  }
}

TEST_F(ServerHttpTest, ErrorsHaveTheirHttpStatusAndAJsonBodyNamingTheField) {
  auto server = start();
  {
    const HttpReply reply = get("/api/v1/runs/4242");
    EXPECT_EQ(reply.status, 404) << reply.body;
    EXPECT_EQ(reply.content_type, "application/json");
    EXPECT_EQ(reply.parsed().at("code"), "NOT_FOUND");
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("4242"), std::string::npos)
        << reply.body;
  }
  {
    const HttpReply reply = post("/api/v1/runs", json{{"specJson", sine_spec(-0.2)}}.dump());
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_EQ(reply.parsed().at("code"), "INVALID_ARGUMENT");
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("wave.focus_amplitude = -0.2"),
              std::string::npos)
        << reply.body;
  }
  {
    const HttpReply reply = post("/api/v1/pairs", R"({"baseSpecs": []})");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("body = "), std::string::npos)
        << reply.body;
  }
  {
    const HttpReply reply = get("/api/v1/runs/abc");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("run_id = 'abc'"),
              std::string::npos)
        << reply.body;
  }
  {
    const HttpReply reply = get("/api/v1/runs?state=DONE");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("state = 'DONE'"),
              std::string::npos)
        << reply.body;
  }
  {  // The event stream refuses an unknown id before it starts.
    const HttpReply reply = get("/api/v1/events?run=4242");
    EXPECT_EQ(reply.status, 404) << reply.body;
    EXPECT_EQ(reply.parsed().at("code"), "NOT_FOUND");
  }
  {  // No dashboard is installed in the test's working directory.
    const HttpReply reply = get("/");
    EXPECT_EQ(reply.status, 404) << reply.body;
    EXPECT_EQ(reply.parsed().at("code"), "NOT_FOUND");
  }
}

TEST_F(ServerHttpTest, ATokenIsRequiredWhenConfigured) {
  const auto token_file = temp_path() / "token";
  std::ofstream(token_file) << "0123456789abcdef-secret\n";
  auto server = start({"--auth-token-file", token_file.string()});
  const HttpReply refused = request(http_port_, http::verb::get, "/api/v1/runs");
  EXPECT_EQ(refused.status, 401) << refused.body;
  EXPECT_EQ(refused.parsed().at("code"), "UNAUTHENTICATED");
  EXPECT_EQ(request(http_port_, http::verb::get, "/api/v1/runs", "", "Bearer wrong").status, 401);
  const HttpReply accepted =
      request(http_port_, http::verb::get, "/api/v1/runs", "", "Bearer 0123456789abcdef-secret");
  EXPECT_EQ(accepted.status, 200) << accepted.body;
}

TEST_F(ServerHttpTest, HttpBeyondLoopbackWithoutATokenIsRefused) {
  const auto refused =
      testing::run_process(testing::project_binary("basintwin-server-testbed"),
                           {"serve", "--data-dir", (temp_path() / "data").string(), "--grpc-listen",
                            "127.0.0.1:0", "--http-listen", "0.0.0.0:0"});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("http-listen = 0.0.0.0:0"), std::string::npos) << refused.err;
}

}  // namespace
}  // namespace basintwin
