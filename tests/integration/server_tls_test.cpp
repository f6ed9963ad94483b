// TLS on the gRPC API (serve --tls-cert FILE --tls-key FILE): the test makes a self-signed
// certificate for 127.0.0.1 with the openssl command, starts the shipped basintwin-server
// with it, and the CLI (basintwin --tls-ca) talks to it while plaintext clients (the CLI
// without --tls-ca, a gRPC insecure channel) fail. Start-up refuses a missing flag, an
// unreadable file, a file that is not PEM and a key that does not match the certificate,
// each naming the flag and the file. With --http-listen the gateway then speaks HTTPS with the
// same certificate: a client that trusts it gets the JSON API, a plain HTTP request gets no
// answer.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;
using nlohmann::json;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;

const std::filesystem::path kOpenssl = "/usr/bin/openssl";

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class ServerTlsTest : public testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    cert_ = temp_path() / "cert.pem";
    key_ = temp_path() / "key.pem";
    other_key_ = temp_path() / "other-key.pem";
    // A P-256 key and a self-signed certificate valid for 127.0.0.1 (and localhost).
    const auto made = testing::run_process(
        kOpenssl,
        {"req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
         "-keyout", key_.string(), "-out", cert_.string(), "-days", "2", "-subj", "/CN=localhost",
         "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"});
    ASSERT_EQ(made.exit_code, 0) << made.err;
    const auto other = testing::run_process(
        kOpenssl, {"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                   "-out", other_key_.string()});
    ASSERT_EQ(other.exit_code, 0) << other.err;
  }

  std::vector<std::string> serve_args(std::vector<std::string> tls) const {
    std::vector<std::string> args{"serve",
                                  "--data-dir",
                                  (temp_path() / "data").string(),
                                  "--grpc-listen",
                                  "127.0.0.1:{port}",
                                  "--grace",
                                  "0.5"};
    args.insert(args.end(), tls.begin(), tls.end());
    return args;
  }
  testing::ProcessResult cli(std::vector<std::string> args) const {
    return testing::run_process(testing::project_binary("basintwin"), args);
  }
  // serve's start-up failure (exit 1) with the message on stderr.
  testing::ProcessResult refused(std::vector<std::string> tls) const {
    auto args = serve_args(std::move(tls));
    args[4] = "127.0.0.1:0";
    return testing::run_process(testing::project_binary("basintwin-server"), args);
  }

  std::filesystem::path cert_;
  std::filesystem::path key_;
  std::filesystem::path other_key_;
};

TEST_F(ServerTlsTest, TheCliTalksTlsWithTheCertificateAndPlaintextClientsFail) {
  testing::ServerProcess server(
      testing::project_binary("basintwin-server"),
      serve_args({"--tls-cert", cert_.string(), "--tls-key", key_.string()}),
      temp_path() / "server.log");
  EXPECT_TRUE(server.wait_for_log("(TLS)")) << server.log();

  const auto over_tls =
      cli({"--server", server.address(), "--tls-ca", cert_.string(), "--output", "json", "cases"});
  ASSERT_EQ(over_tls.exit_code, 0) << over_tls.err << server.log();
  const json cases = json::parse(over_tls.out);
  ASSERT_TRUE(cases.is_array());
  EXPECT_GT(cases.size(), 10u);
  const auto runs = cli({"--server", server.address(), "--tls-ca", cert_.string(), "runs"});
  EXPECT_EQ(runs.exit_code, 0) << runs.err;

  // The CLI without --tls-ca speaks plaintext: the server refuses the handshake.
  const auto plaintext = cli({"--server", server.address(), "--timeout", "5", "cases"});
  EXPECT_EQ(plaintext.exit_code, 5) << "unavailable: " << plaintext.out << plaintext.err;

  // A gRPC insecure channel fails too; one that trusts the certificate succeeds.
  {
    auto stub = v1::Runs::NewStub(
        grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 5s);
    v1::ListRunsResponse response;
    const auto status = stub->ListRuns(&context, {}, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  }
  {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = read_text(cert_);
    auto stub = v1::Runs::NewStub(grpc::CreateChannel(server.address(), grpc::SslCredentials(ssl)));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 30s);
    v1::ListRunsResponse response;
    const auto status = stub->ListRuns(&context, {}, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
  }
  EXPECT_EQ(server.stop(), 0) << server.log();
}

// GET target over HTTPS, trusting only ca_file; throws on a handshake or protocol error.
http::response<http::string_body> https_get(int port, const std::filesystem::path& ca_file,
                                            const std::string& target) {
  asio::io_context io;
  asio::ssl::context context(asio::ssl::context::tls_client);
  context.load_verify_file(ca_file.string());
  context.set_verify_mode(asio::ssl::verify_peer);
  asio::ssl::stream<asio::ip::tcp::socket> stream(io, context);
  stream.set_verify_callback(asio::ssl::host_name_verification("localhost"));
  stream.next_layer().connect(
      {asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
  stream.handshake(asio::ssl::stream_base::client);
  http::request<http::string_body> request{http::verb::get, target, 11};
  request.set(http::field::host, "localhost");
  http::write(stream, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(stream, buffer, response);
  return response;
}

TEST_F(ServerTlsTest, TheHttpGatewaySpeaksHttpsWithTheSameCertificate) {
  const int grpc_port = testing::free_loopback_port();
  auto args = serve_args({"--tls-cert", cert_.string(), "--tls-key", key_.string(), "--http-listen",
                          "127.0.0.1:{port}"});
  args[4] = "127.0.0.1:" + std::to_string(grpc_port);
  testing::ServerProcess server(testing::project_binary("basintwin-server"), args,
                                temp_path() / "server.log");
  EXPECT_TRUE(server.wait_for_log("HTTPS gateway on")) << server.log();

  const auto cases = https_get(server.port(), cert_, "/api/v1/cases");
  ASSERT_EQ(cases.result_int(), 200u) << cases.body();
  EXPECT_GT(json::parse(cases.body()).at("cases").size(), 10u);
  const auto unknown = https_get(server.port(), cert_, "/api/v1/runs/4242");
  EXPECT_EQ(unknown.result_int(), 404u) << unknown.body();

  // Another certificate authority: the client refuses the server's certificate.
  const auto other_cert = temp_path() / "other-cert.pem";
  const auto made =
      testing::run_process(kOpenssl, {"req", "-x509", "-key", other_key_.string(), "-out",
                                      other_cert.string(), "-days", "2", "-subj", "/CN=localhost"});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  EXPECT_THROW(https_get(server.port(), other_cert, "/api/v1/cases"), boost::system::system_error);

  // Plain HTTP to the HTTPS port: the handshake fails and the connection closes unanswered.
  {
    asio::io_context io;
    asio::ip::tcp::socket socket(io);
    socket.connect(
        {asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(server.port())});
    http::request<http::string_body> request{http::verb::get, "/api/v1/cases", 11};
    request.set(http::field::host, "127.0.0.1");
    http::write(socket, request);
    beast::flat_buffer buffer;
    http::response<http::string_body> response;
    beast::error_code error;
    http::read(socket, buffer, response, error);
    EXPECT_TRUE(error) << "a plaintext request got an answer: " << response.result_int();
  }
  EXPECT_EQ(server.stop(), 0) << server.log();
}

TEST_F(ServerTlsTest, StartUpRefusesBadTlsFilesNamingTheFlagAndTheFile) {
  const auto expect_refused = [&](std::vector<std::string> tls, const std::string& fragment) {
    const auto result = refused(tls);
    EXPECT_EQ(result.exit_code, 1) << fragment << "\n" << result.err;
    EXPECT_NE(result.err.find(fragment), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(temp_path() / "data"))
        << "refused before touching the data directory";
  };
  expect_refused({"--tls-cert", cert_.string()}, "tls-key = (missing)");
  expect_refused({"--tls-key", key_.string()}, "tls-cert = (missing)");
  const std::string missing = (temp_path() / "absent.pem").string();
  expect_refused({"--tls-cert", missing, "--tls-key", key_.string()},
                 "tls-cert = " + missing + ": cannot read the file");
  expect_refused({"--tls-cert", cert_.string(), "--tls-key", missing},
                 "tls-key = " + missing + ": cannot read the file");
  expect_refused({"--tls-cert", key_.string(), "--tls-key", key_.string()},
                 "tls-cert = " + key_.string() + ": not a PEM certificate");
  expect_refused({"--tls-cert", cert_.string(), "--tls-key", cert_.string()},
                 "tls-key = " + cert_.string() + ": not an unencrypted PEM private key");
  expect_refused(
      {"--tls-cert", cert_.string(), "--tls-key", other_key_.string()},
      "tls-key = " + other_key_.string() + ": is not the private key of the certificate");
}

}  // namespace
}  // namespace basintwin
