// The HTTP/JSON gateway of the real serve command (basintwin-server-testbed: the same serve
// code over the deterministic sine engine of server/core/test_doubles.hpp), with gRPC on
// the side: a pair submitted over HTTP runs to completion, and its run, series and
// decomposition over HTTP equal what gRPC returns for the same ids (compared field by field
// in protobuf's JSON mapping); errors carry their HTTP status and a JSON body naming the
// field; the event streams (filtered and all-events) deliver updates, the all-events stream
// of runs submitted after subscribing, and keep alive; spectra of a run and of its parts
// peak at the sine's frequency with its amplitude and equal the offline analysis of the same
// samples; a failed decomposition carries its error; the bearer token rule. The catalogue
// and case validation are checked on the shipped basintwin-server (its engine's case rules).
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
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>
#include <thread>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/analysis/spectral.hpp"
#include "engine/io/csv.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/http_client.hpp"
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

using testing::EventStream;
using testing::http_request;
using testing::HttpReply;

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

std::string sine_spec(double amplitude, double duration = 2.0) {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":)" + std::to_string(duration) +
         R"(,"dt":0.01})";
}

bool has_event(const std::vector<json>& events, const std::string& id, const std::string& state) {
  for (const auto& event : events) {
    if (event.at("id") == id && event.at("state") == state) return true;
  }
  return false;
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
  // The batch's decomposition as GetDecomposition returns it; nullopt (the status reported)
  // when the call fails.
  std::optional<v1::Decomposition> grpc_decomposition(const std::string& batch_id) const {
    auto stub = grpc_stub();
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetDecompositionRequest request;
    request.set_batch_id(std::stoll(batch_id));
    v1::Decomposition decomposition;
    const grpc::Status status = stub->GetDecomposition(&context, request, &decomposition);
    if (!status.ok()) {
      ADD_FAILURE() << "GetDecomposition of batch " << batch_id << ": " << status.error_message();
      return std::nullopt;
    }
    return decomposition;
  }
  // The shipped basintwin-server (real engine and catalogue) with both transports.
  std::unique_ptr<testing::ServerProcess> start_shipped() {
    grpc_port_ = testing::free_loopback_port();
    auto server = std::make_unique<testing::ServerProcess>(
        testing::project_binary("basintwin-server"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:" + std::to_string(grpc_port_),
                                 "--http-listen", "127.0.0.1:{port}", "--grace", "0.5"},
        temp_path() / "server.log");
    http_port_ = server->port();
    return server;
  }
  std::shared_ptr<grpc::Channel> grpc_channel() const {
    return grpc::CreateChannel("127.0.0.1:" + std::to_string(grpc_port_),
                               grpc::InsecureChannelCredentials());
  }
  // Polls GET target until it answers 200 (409 meanwhile: not ready yet).
  HttpReply get_when_ready(const std::string& target) const {
    const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
    HttpReply reply;
    while (std::chrono::steady_clock::now() < give_up) {
      reply = get(target);
      if (reply.status != 409) break;
      std::this_thread::sleep_for(50ms);
    }
    return reply;
  }
  HttpReply get(const std::string& target) const {
    return http_request(http_port_, http::verb::get, target);
  }
  HttpReply post(const std::string& target, const std::string& body) const {
    return http_request(http_port_, http::verb::post, target, body);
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
    EXPECT_FALSE(reply.parsed().contains("field")) << "an unknown id names no field";
  }
  {
    const HttpReply reply = post("/api/v1/runs", json{{"specJson", sine_spec(-0.2)}}.dump());
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_EQ(reply.parsed().at("code"), "INVALID_ARGUMENT");
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("wave.focus_amplitude = -0.2"),
              std::string::npos)
        << reply.body;
    // The spec field as the engine names it (a dotted path), for a form to mark.
    EXPECT_EQ(reply.parsed().value("field", ""), "wave.focus_amplitude") << reply.body;
  }
  {  // A request field: its proto name.
    const HttpReply reply = post(
        "/api/v1/pairs", json{{"baseSpecsJson", {sine_spec(0.2)}}, {"phasesDeg", {0, 90}}}.dump());
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "phases_deg") << reply.body;
  }
  {  // An unknown body field is named as sent, with the fields allowed.
    const HttpReply reply = post("/api/v1/pairs", R"({"baseSpecs": []})");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find(
                  "baseSpecs = []: unknown field of basintwin.v1.SubmitPairRequest; allowed: "
                  "baseSpecsJson, phasesDeg"),
              std::string::npos)
        << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "baseSpecs") << reply.body;
  }
  {  // A string where a list belongs.
    const HttpReply reply = post("/api/v1/pairs", json{{"baseSpecsJson", sine_spec(0.2)}}.dump());
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(
        reply.parsed().at("message").get<std::string>().find("base_specs_json = \"{\\\"name\\\""),
        std::string::npos)
        << reply.body;
    EXPECT_NE(
        reply.parsed().at("message").get<std::string>().find(": must be a list (a JSON array)"),
        std::string::npos)
        << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "base_specs_json") << reply.body;
  }
  {  // Malformed JSON is still the body's fault.
    const HttpReply reply = post("/api/v1/pairs", R"({"baseSpecsJson": [)");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "body") << reply.body;
  }
  {  // A typo in a query parameter: refused, naming it and the parameters the path takes.
    const HttpReply reply = get("/api/v1/runs?sate=RUNNING");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_EQ(reply.parsed().at("message"),
              "sate = 'RUNNING': unknown query parameter; allowed: state, batch, case, page_size, "
              "page_token, order, before")
        << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "sate") << reply.body;
    const HttpReply none = get("/api/v1/runs/1?verbose=1");
    EXPECT_EQ(none.status, 400) << none.body;
    EXPECT_NE(none.parsed().at("message").get<std::string>().find("this path takes none"),
              std::string::npos)
        << none.body;
    const HttpReply events = get("/api/v1/events?runs=1");
    EXPECT_EQ(events.status, 400) << events.body;
    EXPECT_EQ(events.parsed().value("field", ""), "runs") << events.body;
  }
  {
    const HttpReply reply = get("/api/v1/runs/abc");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("run_id = 'abc'"),
              std::string::npos)
        << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "run_id") << reply.body;
  }
  {
    const HttpReply reply = get("/api/v1/runs?state=DONE");
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_NE(reply.parsed().at("message").get<std::string>().find("state = 'DONE'"),
              std::string::npos)
        << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "state") << reply.body;
  }
  {  // The test bed serves no catalogue.
    const HttpReply reply = get("/api/v1/cases");
    EXPECT_EQ(reply.status, 404) << reply.body;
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
  const HttpReply refused = http_request(http_port_, http::verb::get, "/api/v1/runs");
  EXPECT_EQ(refused.status, 401) << refused.body;
  EXPECT_EQ(refused.parsed().at("code"), "UNAUTHENTICATED");
  EXPECT_EQ(http_request(http_port_, http::verb::get, "/api/v1/runs", "", {"Bearer wrong"}).status,
            401);
  const HttpReply accepted = http_request(http_port_, http::verb::get, "/api/v1/runs", "",
                                          {"Bearer 0123456789abcdef-secret"});
  EXPECT_EQ(accepted.status, 200) << accepted.body;
  // RFC 7235: the scheme is case-insensitive.
  for (const char* scheme : {"bearer", "BEARER"}) {
    const HttpReply reply = http_request(http_port_, http::verb::get, "/api/v1/runs", "",
                                         {std::string(scheme) + " 0123456789abcdef-secret"});
    EXPECT_EQ(reply.status, 200) << scheme << ": " << reply.body;
  }
  EXPECT_EQ(http_request(http_port_, http::verb::get, "/api/v1/runs", "",
                         {"bearer 0123456789ABCDEF-secret"})
                .status,
            401)
      << "the token itself is case-sensitive";
  // The dashboard's files hold no data: they load without the token (its sign-in form sends
  // the token with every API call); a path outside /api/ that is no file is still 404.
  // (This test server has no dashboard folder: "/" is its 404 naming that, not a 401.)
  EXPECT_NE(http_request(http_port_, http::verb::get, "/").status, 401);
  EXPECT_NE(http_request(http_port_, http::verb::get, "/index.html").status, 401);
  EXPECT_EQ(http_request(http_port_, http::verb::get, "/api/v1/events").status, 401);
  EXPECT_EQ(http_request(http_port_, http::verb::get, "/api/v1/cases").status, 401);
}

TEST_F(ServerHttpTest, HttpBeyondLoopbackWithoutATokenIsRefused) {
  const auto refused =
      testing::run_process(testing::project_binary("basintwin-server-testbed"),
                           {"serve", "--data-dir", (temp_path() / "data").string(), "--grpc-listen",
                            "127.0.0.1:0", "--http-listen", "0.0.0.0:0"});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("http-listen = 0.0.0.0:0"), std::string::npos) << refused.err;
}

// The sine engine's record eta = A cos(w t - psi) + A^2 cos(2 (w t - psi)) at f = 1 Hz over
// 400 samples at dt = 0.01 s: bins of df = 0.25 Hz put 1 Hz and 2 Hz exactly on bins 4 and
// 8, where the rectangular-window amplitude spectrum shows A and A^2 (the normalisation
// docs/analysis.md states: a sinusoid of amplitude a shows as a), to round-off.
TEST_F(ServerHttpTest, SpectraOfARunAndOfItsPartsPeakAtTheSineAndMatchGrpcAndOfflineAnalysis) {
  auto server = start();
  constexpr double kAmplitude = 0.2;
  const HttpReply submitted =
      post("/api/v1/pairs", json{{"baseSpecsJson", {sine_spec(kAmplitude, 3.99)}}}.dump());
  ASSERT_EQ(submitted.status, 200) << submitted.body;
  const std::string batch_id = submitted.parsed().at("batch").at("id");
  const std::string run_id = submitted.parsed().at("runs").at(0).at("id");
  const HttpReply decomposition = get_when_ready("/api/v1/batches/" + batch_id + "/decomposition");
  ASSERT_EQ(decomposition.status, 200) << decomposition.body << server->log();

  // The run's spectrum over HTTP.
  const HttpReply over_http = get("/api/v1/runs/" + run_id + "/spectra?channels=eta.WG1");
  ASSERT_EQ(over_http.status, 200) << over_http.body;
  const json spectra = over_http.parsed().at("spectra");
  ASSERT_EQ(spectra.size(), 1u) << over_http.body;
  const json& spectrum = spectra.at(0);
  EXPECT_EQ(spectrum.at("channel"), "eta.WG1");
  EXPECT_EQ(spectrum.at("window"), "rectangular");
  EXPECT_EQ(spectrum.at("recordSamples"), "400");
  EXPECT_DOUBLE_EQ(spectrum.at("f0Hz").get<double>(), 0.0);
  EXPECT_NEAR(spectrum.at("dfHz").get<double>(), 0.25, 1e-12);
  const auto amplitude = spectrum.at("amplitude").get<std::vector<double>>();
  ASSERT_EQ(amplitude.size(), 201u);  // 0 .. Nyquist (50 Hz)
  EXPECT_NEAR(amplitude[4], kAmplitude, 1e-12);
  EXPECT_NEAR(amplitude[8], kAmplitude * kAmplitude, 1e-12);
  const auto peak = std::max_element(amplitude.begin() + 1, amplitude.end()) - amplitude.begin();
  EXPECT_EQ(peak, 4) << "the largest bin above DC is 1 Hz";

  auto stub = grpc_stub();
  {  // The same over gRPC, field by field.
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetSpectraRequest request;
    request.set_run_id(std::stoll(run_id));
    request.add_channels("eta.WG1");
    v1::SpectraResponse response;
    const auto status = stub->GetSpectra(&context, request, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    expect_same_fields(over_http.parsed(), json::parse(to_json(response)), "spectra");
  }
  {  // The offline analysis of the same stored samples (streamed over gRPC) agrees exactly.
    grpc::ClientContext context;
    set_deadline(context);
    v1::StreamSeriesRequest request;
    request.set_run_id(std::stoll(run_id));
    request.mutable_selection()->add_channels("eta.WG1");
    auto reader = stub->StreamSeries(&context, request);
    std::vector<double> samples;
    double dt = 0.0;
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk)) {
      samples.insert(samples.end(), chunk.values().begin(), chunk.values().end());
      dt = chunk.dt_s();
    }
    ASSERT_TRUE(reader->Finish().ok());
    const analysis::AmplitudeSpectrum offline = analysis::amplitude_spectrum(samples, dt);
    EXPECT_EQ(offline.amplitude, amplitude);
    EXPECT_EQ(offline.df, spectrum.at("dfHz").get<double>());
  }
  {  // The parts: odd carries A at 1 Hz, even A^2 at 2 Hz; fmax keeps bins up to 1.5 Hz.
    const HttpReply parts = get("/api/v1/batches/" + batch_id +
                                "/decomposition/spectra?group=0&channels=eta.WG1.odd,eta.WG1.even");
    ASSERT_EQ(parts.status, 200) << parts.body;
    const json list = parts.parsed().at("spectra");
    ASSERT_EQ(list.size(), 2u);
    const auto odd = list.at(0).at("amplitude").get<std::vector<double>>();
    const auto even = list.at(1).at("amplitude").get<std::vector<double>>();
    EXPECT_EQ(list.at(0).at("channel"), "eta.WG1.odd");
    EXPECT_NEAR(odd[4], kAmplitude, 1e-12);
    EXPECT_NEAR(odd[8], 0.0, 1e-12);
    EXPECT_NEAR(even[8], kAmplitude * kAmplitude, 1e-12);
    EXPECT_NEAR(even[4], 0.0, 1e-12);

    const HttpReply limited =
        get("/api/v1/batches/" + batch_id + "/decomposition/spectra?channels=eta.WG1.odd&fmax=1.5");
    ASSERT_EQ(limited.status, 200) << limited.body;
    EXPECT_EQ(limited.parsed().at("spectra").at(0).at("amplitude").size(), 7u)
        << "bins 0, 0.25, ..., 1.5 Hz";

    grpc::ClientContext context;
    set_deadline(context);
    v1::GetSpectraRequest request;
    request.set_batch_id(std::stoll(batch_id));
    request.add_channels("eta.WG1.odd");
    request.set_max_frequency_hz(1.5);
    v1::SpectraResponse response;
    ASSERT_TRUE(stub->GetSpectra(&context, request, &response).ok());
    expect_same_fields(limited.parsed(), json::parse(to_json(response)), "part spectra");
  }
  {  // Errors: a bad fmax, an unknown channel, both ids over gRPC.
    const HttpReply negative = get("/api/v1/runs/" + run_id + "/spectra?fmax=-1");
    EXPECT_EQ(negative.status, 400) << negative.body;
    EXPECT_EQ(negative.parsed().value("field", ""), "max_frequency_hz") << negative.body;
    const HttpReply text = get("/api/v1/runs/" + run_id + "/spectra?fmax=high");
    EXPECT_EQ(text.status, 400) << text.body;
    EXPECT_EQ(text.parsed().value("field", ""), "fmax") << text.body;
    const HttpReply unknown = get("/api/v1/runs/" + run_id + "/spectra?channels=surge");
    EXPECT_EQ(unknown.status, 404) << unknown.body;
    EXPECT_NE(unknown.parsed().at("message").get<std::string>().find("eta.WG1"), std::string::npos)
        << "the message lists the channels there are: " << unknown.body;

    grpc::ClientContext context;
    set_deadline(context);
    v1::GetSpectraRequest request;
    request.set_batch_id(std::stoll(batch_id));
    request.set_run_id(std::stoll(run_id));
    v1::SpectraResponse response;
    const auto status = stub->GetSpectra(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
    EXPECT_NE(status.error_message().find("exactly one"), std::string::npos)
        << status.error_message();
  }
}

// Subscribe first, then act: the all-events stream has no snapshot, and delivers every
// change of runs and batches created after it opened, then keeps the connection alive.
TEST_F(ServerHttpTest, TheAllEventsStreamDeliversRunsSubmittedAfterSubscribingAndKeepsAlive) {
  // A run that exists before the stream opens and is finished: the stream must not replay
  // it. It ran under an earlier server process on the same data directory, so nothing of
  // its own can still be publishing when the stream opens.
  std::string earlier_id;
  {
    auto first = start();
    const HttpReply earlier = post("/api/v1/runs", json{{"specJson", sine_spec(0.1)}}.dump());
    ASSERT_EQ(earlier.status, 200) << earlier.body;
    earlier_id = earlier.parsed().at("runs").at(0).at("id");
    ASSERT_EQ(get_when_ready("/api/v1/runs/" + earlier_id + "/channels").status, 200);
    EXPECT_EQ(first->stop(), 0);
  }
  auto server = start();

  const auto opened = std::chrono::steady_clock::now();
  EventStream stream(http_port_, "/api/v1/events");
  ASSERT_TRUE(stream.read_until([](const std::string& text) {
    return text.find("\r\n\r\n") != std::string::npos;
  })) << stream.text();
  EXPECT_NE(stream.text().find("Content-Type: text/event-stream"), std::string::npos);

  // Submitted over gRPC after the stream's header arrived (so after it subscribed).
  auto stub = grpc_stub();
  grpc::ClientContext context;
  set_deadline(context);
  v1::SubmitPairRequest request;
  request.add_base_specs_json(sine_spec(0.3));
  v1::SubmitResponse submitted;
  ASSERT_TRUE(stub->SubmitPair(&context, request, &submitted).ok());
  const std::string run_id = std::to_string(submitted.runs(0).id());
  const std::string batch_id = std::to_string(submitted.batch().id());

  ASSERT_TRUE(stream.read_until([&](const std::string&) {
    return has_event(stream.events("run"), run_id, "RUN_STATE_SUCCEEDED") &&
           has_event(stream.events("batch"), batch_id, "RUN_STATE_SUCCEEDED");
  })) << stream.text()
      << server->log();
  const auto runs = stream.events("run");
  EXPECT_TRUE(has_event(runs, run_id, "RUN_STATE_QUEUED")) << "the creation is an event too";
  for (const auto& event : runs) {
    EXPECT_NE(event.at("id"), earlier_id) << "no snapshot of runs that did not change";
  }
  // The final record in the stream is the stored one.
  const HttpReply stored = get("/api/v1/runs/" + run_id);
  json last;
  for (const auto& event : runs) {
    if (event.at("id") == run_id) last = event;
  }
  expect_same_fields(last, stored.parsed(), "streamed run");

  // Nothing else happens: within 15 s of opening (plus slack) a keepalive comment arrives.
  ASSERT_TRUE(stream.read_until(
      [](const std::string& text) { return text.find("\n: keepalive\n\n") != std::string::npos; },
      std::chrono::seconds(25)))
      << stream.text();
  EXPECT_GE(std::chrono::steady_clock::now() - opened, 14s) << "keepalives are 15 s apart";
}

TEST_F(ServerHttpTest, AFailedDecompositionIsReturnedWithItsError) {
  auto server = start();
  // The test bed's HalfSumAnalyzer refuses four-phase sets: the decomposition FAILS.
  const HttpReply submitted =
      post("/api/v1/pairs",
           json{{"baseSpecsJson", {sine_spec(0.2)}}, {"phasesDeg", {0, 90, 180, 270}}}.dump());
  ASSERT_EQ(submitted.status, 200) << submitted.body;
  const std::string batch_id = submitted.parsed().at("batch").at("id");
  const HttpReply over_http = get_when_ready("/api/v1/batches/" + batch_id + "/decomposition");
  ASSERT_EQ(over_http.status, 200) << over_http.body << server->log();
  const json decomposition = over_http.parsed();
  EXPECT_EQ(decomposition.at("state"), "DECOMPOSITION_STATE_FAILED");
  EXPECT_NE(decomposition.at("error").get<std::string>().find("[0, 180] pairs only"),
            std::string::npos)
      << over_http.body;
  EXPECT_TRUE(decomposition.at("parts").empty());

  const auto fetched = grpc_decomposition(batch_id);
  ASSERT_TRUE(fetched.has_value());
  const v1::Decomposition& over_grpc = *fetched;
  expect_same_fields(decomposition, json::parse(to_json(over_grpc)), "failed decomposition");
  // Its parts do not exist.
  const HttpReply series = get("/api/v1/batches/" + batch_id + "/decomposition/series");
  EXPECT_EQ(series.status, 409) << series.body;
  const HttpReply spectra = get("/api/v1/batches/" + batch_id + "/decomposition/spectra");
  EXPECT_EQ(spectra.status, 409) << spectra.body;
}

// The shipped server: the catalogue over HTTP equals CaseCatalog over gRPC, and a user
// case is validated by the engine's case rules, errors naming the field.
TEST_F(ServerHttpTest, TheCatalogueAndCaseValidationOverHttpEqualGrpc) {
  auto server = start_shipped();
  auto catalog = v1::CaseCatalog::NewStub(grpc_channel());
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::ListCasesResponse over_grpc;
    ASSERT_TRUE(catalog->ListCases(&context, {}, &over_grpc).ok());
    ASSERT_GT(over_grpc.cases_size(), 10);
    const HttpReply over_http = get("/api/v1/cases");
    ASSERT_EQ(over_http.status, 200) << over_http.body;
    expect_same_fields(over_http.parsed(), json::parse(to_json(over_grpc)), "cases");
  }
  v1::GetCaseResponse f11;
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetCaseRequest request;
    request.set_name("F11");
    ASSERT_TRUE(catalog->GetCase(&context, request, &f11).ok());
    const HttpReply over_http = get("/api/v1/cases/F11");
    ASSERT_EQ(over_http.status, 200) << over_http.body;
    expect_same_fields(over_http.parsed(), json::parse(to_json(f11)), "case F11");
    const HttpReply unknown = get("/api/v1/cases/F99");
    EXPECT_EQ(unknown.status, 404) << unknown.body;
    EXPECT_EQ(unknown.parsed().value("field", ""), "name") << unknown.body;
  }
  {  // The catalogue's own spec validates to itself, with the catalogue's row.
    const HttpReply over_http =
        post("/api/v1/cases:validate", json{{"specJson", f11.spec_json()}}.dump());
    ASSERT_EQ(over_http.status, 200) << over_http.body;
    const json valid = over_http.parsed();
    EXPECT_EQ(valid.at("canonicalSpecJson"), f11.spec_json());
    EXPECT_EQ(valid.at("caseName"), "F11");
    expect_same_fields(valid.at("summary"), json::parse(to_json(f11.summary())), "summary");

    grpc::ClientContext context;
    set_deadline(context);
    v1::ValidateCaseRequest request;
    request.set_spec_json(f11.spec_json());
    v1::ValidateCaseResponse over_grpc;
    ASSERT_TRUE(catalog->ValidateCase(&context, request, &over_grpc).ok());
    expect_same_fields(valid, json::parse(to_json(over_grpc)), "validation");
  }
  {  // A negative Tp: 400 naming wave.tp, the same message as gRPC's INVALID_ARGUMENT.
    json spec = json::parse(f11.spec_json());
    spec["wave"]["tp"] = -1.0;
    const HttpReply over_http =
        post("/api/v1/cases:validate", json{{"specJson", spec.dump()}}.dump());
    ASSERT_EQ(over_http.status, 400) << over_http.body;
    const json error = over_http.parsed();
    EXPECT_EQ(error.at("code"), "INVALID_ARGUMENT");
    EXPECT_EQ(error.value("field", ""), "wave.tp") << over_http.body;
    EXPECT_NE(error.at("message").get<std::string>().find("wave.tp = -1"), std::string::npos)
        << over_http.body;

    grpc::ClientContext context;
    set_deadline(context);
    v1::ValidateCaseRequest request;
    request.set_spec_json(spec.dump());
    v1::ValidateCaseResponse over_grpc;
    const auto status = catalog->ValidateCase(&context, request, &over_grpc);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(status.error_message(), error.at("message").get<std::string>());

    // Submitting the same spec is refused naming the same field.
    const HttpReply submit = post("/api/v1/runs", json{{"specJson", spec.dump()}}.dump());
    EXPECT_EQ(submit.status, 400) << submit.body;
    EXPECT_EQ(submit.parsed().value("field", ""), "wave.tp") << submit.body;
  }
  {  // Text that is not JSON: the request field.
    const HttpReply reply = post("/api/v1/cases:validate", json{{"specJson", "{\"name\":"}}.dump());
    EXPECT_EQ(reply.status, 400) << reply.body;
    EXPECT_EQ(reply.parsed().value("field", ""), "spec_json") << reply.body;
  }
  {
    const HttpReply reply = get("/api/v1/cases:validate");
    EXPECT_EQ(reply.status, 404) << reply.body;
  }
}

// The test bed's sine, A cos(2 pi t) + A^2 cos(4 pi t) (psi = 0, Tp = 1 s), as a CSV record
// of `rows` samples every dt seconds from t0, with shortest round-trip numbers.
std::string sine_csv(double amplitude, double t0, double dt, int rows) {
  std::string text = "time,eta.WG1\n";
  for (int i = 0; i < rows; ++i) {
    const double t = t0 + i * dt;
    const double theta = 2.0 * std::numbers::pi * t;
    char line[96];
    std::snprintf(line, sizeof line, "%.17g,%.17g\n", t,
                  amplitude * std::cos(theta) + amplitude * amplitude * std::cos(2.0 * theta));
    text += line;
  }
  return text;
}

std::vector<double> values_of(const std::string& csv) {
  std::vector<double> values;
  std::stringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) values.push_back(std::stod(line.substr(line.find(',') + 1)));
  return values;
}

// Measured against simulated: a CSV upload over HTTP becomes a MEASURED run that pairs like
// a simulation and compares with one sampled differently; HTTP equals gRPC; the metrics
// equal engine/analysis compare_series of the same samples resampled in the test; errors
// name the CSV line, the size limit is 413, runs without a common span are 409.
TEST_F(ServerHttpTest, TheTypedSummaryOverHttpEqualsGrpcAndTheOfflineAnalysis) {
  // The shipped server's analyzer (engine/analysis) decomposes an uploaded crest/trough pair
  // of A cos(2 pi t) +- ... : crest x0 = A c1 + A^2 c2, trough x180 = -A c1 + A^2 c2, so the
  // odd part is A c1 and the even part A^2 c2 (docs/analysis.md). Its typed summary
  // (runs.proto DecompositionSummary) must be the same over HTTP and gRPC, and carry the
  // numbers engine/analysis summarize gives offline for the same records.
  auto server = start_shipped();
  constexpr double kAmplitude = 0.2;
  const std::string crest = sine_csv(kAmplitude, 0.0, 0.01, 400);
  const std::string trough = sine_csv(-kAmplitude, 0.0, 0.01, 400);
  const HttpReply first = post("/api/v1/uploads?case=basin-7&phase=0&kind=PAIR", crest);
  ASSERT_EQ(first.status, 200) << first.body;
  const std::string batch_id = first.parsed().at("batch").at("id");
  const HttpReply second = post("/api/v1/uploads?case=basin-7&phase=180&batch=" + batch_id, trough);
  ASSERT_EQ(second.status, 200) << second.body;
  const HttpReply over_http = get_when_ready("/api/v1/batches/" + batch_id + "/decomposition");
  ASSERT_EQ(over_http.status, 200) << over_http.body << server->log();

  const auto fetched = grpc_decomposition(batch_id);
  ASSERT_TRUE(fetched.has_value());
  const v1::Decomposition& over_grpc = *fetched;
  expect_same_fields(over_http.parsed(), json::parse(to_json(over_grpc)), "decomposition");
  const json typed_http = over_http.parsed().at("summary");
  expect_same_fields(typed_http, json::parse(to_json(over_grpc.summary())), "summary");

  // Offline: the same records through engine/analysis, as the server's analyzer runs them.
  const io::TimeSeriesTable x0 = io::parse_csv(crest, "crest");
  const io::TimeSeriesTable x180 = io::parse_csv(trough, "trough");
  const std::vector<analysis::PhaseMember> members{{"crest", &x0}, {"trough", &x180}};
  const auto offline = analysis::summarize(analysis::decompose(members, {}));
  const v1::DecompositionSummary& summary = over_grpc.summary();
  ASSERT_EQ(summary.channels_size(), 1);
  ASSERT_EQ(offline.size(), 1u);
  const auto& channel = summary.channels(0);
  EXPECT_EQ(channel.channel(), "eta.WG1");
  EXPECT_EQ(channel.unit(), "m");
  EXPECT_FALSE(channel.negligible());
  // The server's time grid is start + i dt from the upload's estimated step, the offline one
  // the CSV's times: both decompose the same samples; 1e-12 allows for the step's rounding.
  constexpr double kSameAnalysis = 1e-12;
  EXPECT_CLOSE(channel.baseline(), offline[0].baseline, kSameAnalysis, 1e-15);
  ASSERT_EQ(channel.parts_size(), static_cast<int>(offline[0].parts.size()));
  for (int p = 0; p < channel.parts_size(); ++p) {
    const auto& want = offline[0].parts[static_cast<std::size_t>(p)];
    const auto& got = channel.parts(p);
    EXPECT_EQ(got.part(), want.part);
    EXPECT_CLOSE(got.peak(), want.peak.peak, kSameAnalysis, 1e-15) << want.part;
    ASSERT_TRUE(got.has_ratio_to_odd()) << want.part;
    EXPECT_CLOSE(got.ratio_to_odd(), want.peak.ratio_to_odd, kSameAnalysis, 1e-15) << want.part;
  }
  // The closed form: the odd peak is A (at t = 0, a sample), and over HTTP the ratio is a
  // JSON number under its lowerCamelCase name.
  EXPECT_CLOSE(channel.parts(0).peak(), kAmplitude, 1e-12, 0.0);
  EXPECT_EQ(typed_http.at("channels").at(0).at("parts").at(0).at("ratioToOdd"), 1.0);
}

TEST_F(ServerHttpTest, CsvUploadsAndComparisonsOverHttpEqualGrpcAndTheOfflineAnalysis) {
  auto server = start({"--max-upload-samples", "500"});
  constexpr double kAmplitude = 0.2;
  // The simulation: 400 samples at 0.01 s.
  const HttpReply simulated =
      post("/api/v1/runs", json{{"specJson", sine_spec(kAmplitude, 3.99)}}.dump());
  ASSERT_EQ(simulated.status, 200) << simulated.body;
  const std::string sim_id = simulated.parsed().at("runs").at(0).at("id");
  ASSERT_EQ(get_when_ready("/api/v1/runs/" + sim_id + "/channels").status, 200);

  // The "basin record": the same sine at 0.02 s, 200 samples.
  const std::string record = sine_csv(kAmplitude, 0.0, 0.02, 200);
  const HttpReply uploaded = post("/api/v1/uploads?case=basin-42&phase=0", record);
  ASSERT_EQ(uploaded.status, 200) << uploaded.body;
  const json upload = uploaded.parsed();
  EXPECT_EQ(upload.at("run").at("source"), "RUN_SOURCE_MEASURED");
  EXPECT_EQ(upload.at("run").at("state"), "RUN_STATE_SUCCEEDED");
  EXPECT_EQ(upload.at("run").at("caseName"), "basin-42");
  EXPECT_EQ(upload.at("batch").at("kind"), "BATCH_KIND_SINGLE");
  const std::string measured_id = upload.at("run").at("id");
  const HttpReply stored = get("/api/v1/runs/" + measured_id + "/series");
  ASSERT_EQ(stored.status, 200) << stored.body;
  EXPECT_EQ(stored.parsed().at("series").at(0).at("values").get<std::vector<double>>(),
            values_of(record))
      << "the CSV's values are stored exactly";

  // The simulation's samples, fetched over gRPC, for the offline reference.
  auto stub = grpc_stub();
  std::vector<double> sim;
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::StreamSeriesRequest request;
    request.set_run_id(std::stoll(sim_id));
    auto reader = stub->StreamSeries(&context, request);
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk))
      sim.insert(sim.end(), chunk.values().begin(), chunk.values().end());
    ASSERT_TRUE(reader->Finish().ok());
  }
  ASSERT_EQ(sim.size(), 400u);
  const std::vector<double> measured = values_of(record);

  const auto compare_both = [&](const std::string& query, v1::CompareRunsRequest request) {
    const HttpReply over_http = get("/api/v1/compare?" + query);
    EXPECT_EQ(over_http.status, 200) << over_http.body;
    grpc::ClientContext context;
    set_deadline(context);
    v1::CompareRunsResponse over_grpc;
    const auto status = stub->CompareRuns(&context, request, &over_grpc);
    EXPECT_TRUE(status.ok()) << status.error_message();
    expect_same_fields(over_http.parsed(), json::parse(to_json(over_grpc)), "comparison");
    return over_grpc;
  };
  v1::CompareRunsRequest request;
  request.set_run_a(std::stoll(measured_id));
  request.set_run_b(std::stoll(sim_id));
  {  // Measured (reference) against simulated: the simulation's samples at the record's
     // times are its every other sample, so the runs agree but for rounding.
    const auto response = compare_both("a=" + measured_id + "&b=" + sim_id, request);
    ASSERT_EQ(response.comparisons_size(), 1);
    const auto& c = response.comparisons(0);
    EXPECT_EQ(c.channel(), "eta.WG1");
    EXPECT_EQ(c.samples(), 200);
    std::vector<double> every_other;
    for (std::size_t i = 0; i < sim.size(); i += 2) every_other.push_back(sim[i]);
    const analysis::Comparison offline = analysis::compare_series(every_other, measured, 0.02);
    EXPECT_NEAR(c.nrmse(), offline.nrmse, 1e-12);
    EXPECT_NEAR(c.correlation(), offline.correlation, 1e-12);
    EXPECT_NEAR(c.peak_ratio(), offline.peak_ratio, 1e-12);
    EXPECT_NEAR(c.lag_s(), offline.lag_s, 1e-12);
    EXPECT_LT(c.nrmse(), 1e-12) << "the same sine";
    EXPECT_NEAR(c.correlation(), 1.0, 1e-12);
    EXPECT_NEAR(c.peak_a(), kAmplitude + kAmplitude * kAmplitude, 1e-12) << "at t = 0";
  }
  {  // Simulated (reference) against measured: the record is interpolated linearly at the
     // simulation's odd samples, which a test-side interpolation reproduces.
    v1::CompareRunsRequest reverse;
    reverse.set_run_a(std::stoll(sim_id));
    reverse.set_run_b(std::stoll(measured_id));
    const auto response = compare_both("a=" + sim_id + "&b=" + measured_id, reverse);
    ASSERT_EQ(response.comparisons_size(), 1);
    const auto& c = response.comparisons(0);
    // The common span is [0, 3.98] s: the simulation's samples 0 .. 398.
    EXPECT_EQ(c.samples(), 399);
    EXPECT_NEAR(c.end_time_s(), 3.98, 1e-12);
    std::vector<double> reference(sim.begin(), sim.begin() + 399);
    std::vector<double> interpolated;
    for (std::size_t i = 0; i < 399; ++i) {
      interpolated.push_back(i % 2 == 0 ? measured[i / 2]
                                        : 0.5 * (measured[i / 2] + measured[i / 2 + 1]));
    }
    const analysis::Comparison offline = analysis::compare_series(interpolated, reference, 0.01);
    EXPECT_NEAR(c.nrmse(), offline.nrmse, 1e-12);
    EXPECT_NEAR(c.correlation(), offline.correlation, 1e-12);
    EXPECT_NEAR(c.peak_ratio(), offline.peak_ratio, 1e-12);
    EXPECT_GT(c.nrmse(), 1e-4)
        << "linear interpolation of a 25-points-per-period sine is not exact";
  }
  {  // A window.
    v1::CompareRunsRequest windowed = request;
    windowed.set_from_s(1.0);
    windowed.set_to_s(2.0);
    const auto response = compare_both(
        "a=" + measured_id + "&b=" + sim_id + "&channels=eta.WG1&from=1&to=2", windowed);
    ASSERT_EQ(response.comparisons_size(), 1);
    EXPECT_EQ(response.comparisons(0).samples(), 51);
    EXPECT_NEAR(response.comparisons(0).start_time_s(), 1.0, 1e-12);
  }
  {  // Units and round-off. Two records of a unidirectional case: surge of 0.1 m and a sway
     // of 1e-17 m (round-off beside it, the summary's negligible rule: at most 1e-9 of the
     // largest peak of its unit). Each channel is named with its unit; sway is flagged so that
     // its ratios are not read as a misfit; and a record compared with its exact copy has
     // lag 0, not the FFT's round-off (3.9e-15 s before).
    std::string text = "time,surge,sway\n";
    for (int i = 0; i < 200; ++i) {
      const double t = 0.02 * i;
      char line[128];
      std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g\n", t,
                    0.1 * std::sin(2.0 * std::numbers::pi * t), 1e-17 * std::cos(3.0 * t));
      text += line;
    }
    const HttpReply first = post("/api/v1/uploads?case=uni-a&phase=0", text);
    const HttpReply second = post("/api/v1/uploads?case=uni-b&phase=0", text);
    ASSERT_EQ(first.status, 200) << first.body;
    ASSERT_EQ(second.status, 200) << second.body;
    const std::string a = first.parsed().at("run").at("id");
    const std::string b = second.parsed().at("run").at("id");
    v1::CompareRunsRequest same;
    same.set_run_a(std::stoll(a));
    same.set_run_b(std::stoll(b));
    const auto response = compare_both("a=" + a + "&b=" + b, same);
    ASSERT_EQ(response.comparisons_size(), 2);
    const auto& surge = response.comparisons(0);
    const auto& sway = response.comparisons(1);
    EXPECT_EQ(surge.channel(), "surge");
    EXPECT_EQ(surge.unit(), "m");
    EXPECT_FALSE(surge.negligible());
    EXPECT_EQ(surge.lag_s(), 0.0);
    EXPECT_EQ(surge.nrmse(), 0.0);
    EXPECT_EQ(sway.unit(), "m");
    EXPECT_TRUE(sway.negligible());
    // Alone, sway has no larger channel of its unit to be round-off beside.
    v1::CompareRunsRequest alone = same;
    alone.add_channels("sway");
    const auto sway_alone = compare_both("a=" + a + "&b=" + b + "&channels=sway", alone);
    ASSERT_EQ(sway_alone.comparisons_size(), 1);
    EXPECT_FALSE(sway_alone.comparisons(0).negligible());
  }
  {  // A record 100 s later shares no time span with the simulation: 409 naming both.
    const HttpReply later =
        post("/api/v1/uploads?case=later&phase=0", sine_csv(0.1, 100.0, 0.02, 50));
    ASSERT_EQ(later.status, 200) << later.body;
    const std::string later_id = later.parsed().at("run").at("id");
    const HttpReply refused = get("/api/v1/compare?a=" + sim_id + "&b=" + later_id);
    EXPECT_EQ(refused.status, 409) << refused.body;
    const std::string message = refused.parsed().at("message");
    EXPECT_NE(message.find("run " + sim_id), std::string::npos) << message;
    EXPECT_NE(message.find("run " + later_id), std::string::npos) << message;
    EXPECT_NE(message.find("no time span"), std::string::npos) << message;
    const HttpReply missing = get("/api/v1/compare?a=" + sim_id);
    EXPECT_EQ(missing.status, 400) << missing.body;
    EXPECT_EQ(missing.parsed().value("field", ""), "b") << missing.body;
  }
  {  // Measured twins uploaded over HTTP pair and decompose.
    const HttpReply crest = post("/api/v1/uploads?case=basin-pair&phase=0&kind=pair", record);
    ASSERT_EQ(crest.status, 200) << crest.body;
    EXPECT_EQ(crest.parsed().at("batch").at("kind"), "BATCH_KIND_PAIR");
    const std::string batch_id = crest.parsed().at("batch").at("id");
    const HttpReply trough = post("/api/v1/uploads?case=basin-pair&phase=180&batch=" + batch_id,
                                  sine_csv(-kAmplitude, 0.0, 0.02, 200));
    ASSERT_EQ(trough.status, 200) << trough.body;
    EXPECT_EQ(trough.parsed().at("batch").at("id"), batch_id);
    const HttpReply decomposition =
        get_when_ready("/api/v1/batches/" + batch_id + "/decomposition");
    ASSERT_EQ(decomposition.status, 200) << decomposition.body;
    EXPECT_EQ(decomposition.parsed().at("state"), "DECOMPOSITION_STATE_SUCCEEDED");
    // A record cannot join a batch of simulated runs: 400 naming batch_id and what it takes
    // (it used to fail later, as a phase conflict).
    const std::string simulated_batch = simulated.parsed().at("batch").at("id");
    const HttpReply refused =
        post("/api/v1/uploads?case=basin-x&phase=0&batch=" + simulated_batch, record);
    EXPECT_EQ(refused.status, 400) << refused.body;
    EXPECT_EQ(refused.parsed().value("field", ""), "batch_id") << refused.body;
    EXPECT_NE(refused.body.find("holds simulated runs; a measured record joins only a batch of "
                                "measured records"),
              std::string::npos)
        << refused.body;
  }
  {  // A ragged row names its line; an empty cell its line and column; both field "body".
    const HttpReply ragged = post("/api/v1/uploads?case=bad", "time,eta.WG1\n0,1\n0.02\n");
    EXPECT_EQ(ragged.status, 400) << ragged.body;
    EXPECT_EQ(ragged.parsed().value("field", ""), "body");
    EXPECT_NE(ragged.body.find("upload:3"), std::string::npos) << ragged.body;
    const HttpReply gap = post("/api/v1/uploads?case=bad", "time,eta.WG1\n0,1\n0.02,\n0.04,3\n");
    EXPECT_EQ(gap.status, 400) << gap.body;
    EXPECT_NE(gap.body.find("upload:3: column 2"), std::string::npos) << gap.body;
    const HttpReply phase = post("/api/v1/uploads?case=bad&phase=400", record);
    EXPECT_EQ(phase.status, 400) << phase.body;
    EXPECT_EQ(phase.parsed().value("field", ""), "phase_deg");
    // Over the server's --max-upload-samples 500: 413, as the gRPC upload is refused.
    const HttpReply large = post("/api/v1/uploads?case=big", sine_csv(0.1, 0.0, 0.01, 501));
    EXPECT_EQ(large.status, 413) << large.body;
    EXPECT_EQ(large.parsed().at("code"), "RESOURCE_EXHAUSTED");
  }
}

// The sine pair as a measured pair would record it with a gauge gain g and an offset c:
// Y = g X + c for both twins. The two-phase separation then gives odd_Y = g odd_X exactly
// (the offset cancels in (Y0 - Y180) / 2) and even_Y = g even_X + c. Compared part by part
// with the measured pair as the reference a and the simulation as b, on the same grid:
// odd: b - a = (1 - g) odd_X, peak ratio 1 / g, NRMSE |1 - g| / g, correlation 1, lag 0;
// even: b - a = (1 - g) even_X - c. These are exact but for the rounding of the sums
// (tolerance 1e-12 relative, 1e-15 m absolute on 0.2 m records).
TEST_F(ServerHttpTest, DecompositionsComparePartByPartWithTheAnalyticGainAndOffset) {
  auto server = start();
  constexpr double kAmplitude = 0.2;
  constexpr double kGain = 1.25;
  constexpr double kOffset = 0.002;  // [m]
  const HttpReply simulated =
      post("/api/v1/pairs", json{{"baseSpecsJson", {sine_spec(kAmplitude)}}}.dump());
  ASSERT_EQ(simulated.status, 200) << simulated.body;
  const std::string sim_batch = simulated.parsed().at("batch").at("id");
  ASSERT_EQ(get_when_ready("/api/v1/batches/" + sim_batch + "/decomposition").status, 200);

  // The twins' samples over HTTP, then the "measured" records g X + c as CSV uploads.
  std::vector<std::vector<double>> twins;
  std::string measured_batch;
  for (int twin = 0; twin < 2; ++twin) {
    const std::string run_id = simulated.parsed().at("runs").at(twin).at("id");
    const HttpReply series = get("/api/v1/runs/" + run_id + "/series?channels=eta.WG1");
    ASSERT_EQ(series.status, 200) << series.body;
    const json chunk = series.parsed().at("series").at(0);
    twins.push_back(chunk.at("values").get<std::vector<double>>());
    std::string csv = "time,eta.WG1\n";
    for (std::size_t i = 0; i < twins.back().size(); ++i) {
      char line[96];
      std::snprintf(line, sizeof line, "%.17g,%.17g\n", 0.01 * static_cast<double>(i),
                    kGain * twins.back()[i] + kOffset);
      csv += line;
    }
    const std::string target = twin == 0
                                   ? "/api/v1/uploads?case=basin&phase=0&kind=PAIR"
                                   : "/api/v1/uploads?case=basin&phase=180&batch=" + measured_batch;
    const HttpReply uploaded = post(target, csv);
    ASSERT_EQ(uploaded.status, 200) << uploaded.body;
    measured_batch = uploaded.parsed().at("batch").at("id");
  }
  ASSERT_EQ(get_when_ready("/api/v1/batches/" + measured_batch + "/decomposition").status, 200);

  const std::string query = "a=" + measured_batch + "&b=" + sim_batch + "&series=true";
  const HttpReply over_http = get("/api/v1/compare/decompositions?" + query);
  ASSERT_EQ(over_http.status, 200) << over_http.body;
  v1::CompareDecompositionsRequest request;
  request.mutable_a()->set_batch_id(std::stoll(measured_batch));
  request.mutable_b()->set_batch_id(std::stoll(sim_batch));
  request.set_include_series(true);
  v1::CompareDecompositionsResponse response;
  {
    grpc::ClientContext context;
    set_deadline(context);
    const auto status = grpc_stub()->CompareDecompositions(&context, request, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
  }
  expect_same_fields(over_http.parsed(), json::parse(to_json(response)), "part comparison");
  ASSERT_EQ(response.parts_size(), 2);  // the test bed's analyzer: odd and even
  const std::size_t n = twins[0].size();
  for (const auto& part : response.parts()) {
    const auto& c = part.comparison();
    EXPECT_EQ(part.channel(), "eta.WG1");
    EXPECT_EQ(c.unit(), "m");
    EXPECT_FALSE(c.negligible());
    ASSERT_EQ(part.a_size(), static_cast<int>(n));
    ASSERT_EQ(part.difference_size(), static_cast<int>(n));
    EXPECT_EQ(part.start_time_s(), 0.0);
    EXPECT_NEAR(part.dt_s(), 0.01, 1e-15);
    const bool odd = part.kind() == "odd";
    ASSERT_TRUE(odd || part.kind() == "even") << part.part();
    for (std::size_t i = 0; i < n; ++i) {
      const double x = odd ? 0.5 * (twins[0][i] - twins[1][i]) : 0.5 * (twins[0][i] + twins[1][i]);
      const double expected = odd ? (1.0 - kGain) * x : (1.0 - kGain) * x - kOffset;
      ASSERT_NEAR(part.difference(static_cast<int>(i)), expected, 1e-15) << part.part() << " " << i;
      ASSERT_EQ(part.difference(static_cast<int>(i)),
                part.b(static_cast<int>(i)) - part.a(static_cast<int>(i)));
      ASSERT_NEAR(part.b(static_cast<int>(i)), x, 1e-15) << "b is the simulation's part";
    }
    if (odd) {
      EXPECT_NEAR(c.peak_ratio(), 1.0 / kGain, 1e-12);
      EXPECT_NEAR(c.nrmse(), (kGain - 1.0) / kGain, 1e-12);
      EXPECT_NEAR(c.correlation(), 1.0, 1e-12);
      EXPECT_EQ(c.lag_s(), 0.0);
      EXPECT_NEAR(c.peak_a(), kGain * kAmplitude, 1e-12);
    } else {  // the metrics of the returned series, computed offline
      const std::vector<double> a(part.a().begin(), part.a().end());
      const std::vector<double> b(part.b().begin(), part.b().end());
      const analysis::Comparison offline = analysis::compare_series(b, a, 0.01);
      EXPECT_NEAR(c.nrmse(), offline.nrmse, 1e-12);
      EXPECT_NEAR(c.correlation(), offline.correlation, 1e-12);
      EXPECT_NEAR(c.peak_ratio(), offline.peak_ratio, 1e-12);
      EXPECT_GT(c.nrmse(), 0.1) << "the offset is a real misfit of the even part";
    }
  }
  {  // Without series: metrics only; decimation thins the series; bad requests name the field.
    const json metrics = get_when_ready("/api/v1/compare/decompositions?a=" + measured_batch +
                                        "&b=" + sim_batch + "&parts=eta.WG1.odd")
                             .parsed();
    ASSERT_EQ(metrics.at("parts").size(), 1u);
    EXPECT_TRUE(metrics.at("parts").at(0).at("a").empty());
    const json thin = get("/api/v1/compare/decompositions?" + query + "&decimation=10").parsed();
    EXPECT_EQ(thin.at("parts").at(0).at("a").size(), (n + 9) / 10);
    const HttpReply missing = get("/api/v1/compare/decompositions?a=" + measured_batch +
                                  "&b=" + sim_batch + "&parts=surge.odd");
    EXPECT_EQ(missing.status, 404) << missing.body;
    EXPECT_NE(missing.body.find("parts = 'surge.odd'"), std::string::npos) << missing.body;
    const HttpReply group = get("/api/v1/compare/decompositions?a=" + measured_batch +
                                "&b=" + sim_batch + "&b_group=3");
    EXPECT_EQ(group.status, 400) << group.body;
    EXPECT_EQ(group.parsed().value("field", ""), "group_index");
    const HttpReply unknown = get("/api/v1/compare/decompositions?a=1&b=2&bogus=1");
    EXPECT_EQ(unknown.status, 400);
  }
}

// Newest-first paging and retention over HTTP: the query parameters, the DELETE and POST
// routes, the all-or-nothing refusal as 409, and a dry run that deletes nothing.
TEST_F(ServerHttpTest, NewestFirstListingAndDeleteAndPruneOverHttp) {
  auto server = start();
  std::vector<std::string> batches;
  for (int i = 0; i < 3; ++i) {
    const HttpReply submitted =
        post("/api/v1/runs", json{{"specJson", sine_spec(0.1 + 0.01 * i)}}.dump());
    ASSERT_EQ(submitted.status, 200) << submitted.body;
    batches.push_back(submitted.parsed().at("batch").at("id"));
  }
  for (const auto& id : batches) {
    const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
    while (get("/api/v1/batches/" + id).parsed().at("state") != "RUN_STATE_SUCCEEDED" &&
           std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(20ms);
    }
  }
  const json page = get("/api/v1/batches?order=newest_first&page_size=2").parsed();
  ASSERT_EQ(page.at("batches").size(), 2u);
  EXPECT_EQ(page.at("batches").at(0).at("id"), batches[2]);
  EXPECT_EQ(page.at("batches").at(1).at("id"), batches[1]);
  const json next = get("/api/v1/batches?order=NEWEST_FIRST&page_size=2&page_token=" +
                        page.at("nextPageToken").get<std::string>())
                        .parsed();
  ASSERT_EQ(next.at("batches").size(), 1u);
  EXPECT_EQ(next.at("batches").at(0).at("id"), batches[0]);
  const json runs =
      get("/api/v1/runs?order=newest_first&before=" +
          get("/api/v1/batches/" + batches[2]).parsed().at("runIds").at(0).get<std::string>())
          .parsed();
  EXPECT_EQ(runs.at("runs").size(), 2u);
  const HttpReply bad_order = get("/api/v1/runs?order=sideways");
  EXPECT_EQ(bad_order.status, 400);
  EXPECT_EQ(bad_order.parsed().value("field", ""), "order");
  const HttpReply stale_token =
      get("/api/v1/batches?page_token=" + page.at("nextPageToken").get<std::string>());
  EXPECT_EQ(stale_token.status, 400) << stale_token.body;

  // The all-changes stream, opened before the deletions, reports each one (and no dry run).
  EventStream stream(http_port_, "/api/v1/events");
  ASSERT_TRUE(stream.read_until(
      [](const std::string& text) { return text.find("text/event-stream") != std::string::npos; }));
  // A dry run deletes nothing; DELETE of the batch then removes it.
  const HttpReply dry = http_request(http_port_, http::verb::delete_,
                                     "/api/v1/batches/" + batches[0] + "?dry_run=true");
  ASSERT_EQ(dry.status, 200) << dry.body;
  EXPECT_TRUE(dry.parsed().at("dryRun").get<bool>());
  EXPECT_EQ(dry.parsed().at("batchIds").at(0), batches[0]);
  EXPECT_EQ(dry.parsed().at("sampleBytes"), "1608");  // 201 float64 samples
  EXPECT_EQ(get("/api/v1/batches/" + batches[0]).status, 200);
  const HttpReply gone =
      http_request(http_port_, http::verb::delete_, "/api/v1/batches/" + batches[0]);
  ASSERT_EQ(gone.status, 200) << gone.body;
  EXPECT_EQ(get("/api/v1/batches/" + batches[0]).status, 404);
  // A running run is refused (409, nothing deleted) naming why.
  const HttpReply blocked = post(
      "/api/v1/runs",
      json{{"specJson", R"({"name":"F11","wave":{"focus_amplitude":0.3},"block":true})"}}.dump());
  ASSERT_EQ(blocked.status, 200) << blocked.body;
  const std::string blocked_batch = blocked.parsed().at("batch").at("id");
  const HttpReply refused =
      post("/api/v1/delete", json{{"batchIds", {batches[1], blocked_batch}}}.dump());
  EXPECT_EQ(refused.status, 409) << refused.body;
  EXPECT_NE(refused.body.find("cancel it first"), std::string::npos) << refused.body;
  EXPECT_EQ(get("/api/v1/batches/" + batches[1]).status, 200);
  // Prune by state: the finished ones go, the active one is never selected.
  const HttpReply pruned = post("/api/v1/prune", json{{"states", {"RUN_STATE_SUCCEEDED"}}}.dump());
  ASSERT_EQ(pruned.status, 200) << pruned.body;
  EXPECT_EQ(pruned.parsed().at("batchIds"), json({batches[1], batches[2]}));
  const HttpReply nothing = post("/api/v1/prune", "{}");
  EXPECT_EQ(nothing.status, 400) << nothing.body;
  // The stream's deletions: the DELETE's, then the prune's, each with the ids it answered.
  ASSERT_TRUE(stream.read_until([](const std::string& text) {
    std::size_t count = 0;
    for (auto at = text.find("event: deleted\n"); at != std::string::npos;
         at = text.find("event: deleted\n", at + 1)) {
      ++count;
    }
    return count >= 2 && text.rfind("\n\n") + 2 == text.size();
  })) << stream.text();
  const auto deletions = stream.events("deleted");
  ASSERT_EQ(deletions.size(), 2u) << stream.text();
  EXPECT_EQ(deletions[0].at("batchIds"), json({batches[0]}));
  EXPECT_EQ(deletions[0].at("runIds"), gone.parsed().at("runIds"));
  EXPECT_EQ(deletions[1].at("batchIds"), json({batches[1], batches[2]}));
  EXPECT_EQ(deletions[1].at("runIds"), pruned.parsed().at("runIds"));
  EXPECT_EQ(post("/api/v1/runs/" + blocked.parsed().at("runs").at(0).at("id").get<std::string>() +
                     ":cancel",
                 "")
                .status,
            200);
}

}  // namespace
}  // namespace basintwin
