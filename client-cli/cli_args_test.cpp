// Unit tests of argument handling and of the status-to-exit-code mapping: usage errors,
// bad values rejected (naming the option) before any call, --help and --version, and the
// sentences for gRPC failures. The one test that dials uses a port nothing listens on.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "client-cli/commands.hpp"
#include "client-cli/options.hpp"
#include "client-cli/status.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::cli {
namespace {

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

Result run(std::vector<std::string> args) {
  args.insert(args.begin(), "basintwin");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::ostringstream err;
  const int code = run_cli(static_cast<int>(argv.size()), argv.data(), Io{out, err, false, false});
  return {code, out.str(), err.str()};
}

TEST(CliArgs, HelpAndVersionSucceedOnStdout) {
  const auto help = run({"--help"});
  EXPECT_EQ(help.code, 0);
  for (const char* command : {"cases", "submit", "batch", "runs", "show", "watch", "cancel",
                              "series", "decomposition", "upload", "compare"}) {
    EXPECT_NE(help.out.find(command), std::string::npos) << command;
  }
  const auto submit_help = run({"submit", "--help"});
  EXPECT_EQ(submit_help.code, 0);
  EXPECT_NE(submit_help.out.find("basintwin submit F11 --paired --wait"), std::string::npos);
  const auto version = run({"--version"});
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.out.find("basintwin"), std::string::npos);
}

TEST(CliArgs, CommandLineMistakesAreUsageErrors) {
  EXPECT_EQ(run({}).code, 2);                                             // no command
  EXPECT_EQ(run({"frobnicate"}).code, 2);                                 // unknown command
  EXPECT_EQ(run({"runs", "--bogus"}).code, 2);                            // unknown option
  EXPECT_EQ(run({"show"}).code, 2);                                       // missing ID
  EXPECT_EQ(run({"submit", "F11", "--paired", "--four-phase"}).code, 2);  // exclusive
  EXPECT_EQ(run({"submit", "F11", "--phase", "90", "--paired"}).code, 2);
  EXPECT_EQ(run({"--output", "xml", "runs"}).code, 2);
  EXPECT_EQ(run({"--timeout", "-1", "runs"}).code, 2);
  // Parse errors use the one error line (docs/cli.md) and say what is allowed, briefly.
  const auto zero = run({"--timeout", "0", "runs"});
  EXPECT_EQ(zero.code, 2);
  EXPECT_EQ(zero.err.rfind("basintwin: error: --timeout: 0 is not a number of seconds > 0", 0), 0u)
      << zero.err;
  EXPECT_LT(zero.err.size(), 200u) << zero.err;
  const auto unknown = run({"frobnicate"});
  EXPECT_EQ(unknown.err.rfind("basintwin: error: ", 0), 0u) << unknown.err;
  EXPECT_NE(unknown.err.find("--help"), std::string::npos) << unknown.err;
  EXPECT_EQ(run({"upload", "x.csv", "--label", "L"}).code, 2);  // --phase required
  const auto neither = run({"submit"});
  EXPECT_EQ(neither.code, 2);
  EXPECT_NE(neither.err.find("CASE or --spec FILE"), std::string::npos);
  EXPECT_EQ(run({"batch"}).code, 2);
}

TEST(CliArgs, BadValuesNameTheOptionAndExitInvalidArgument) {
  struct Case {
    std::vector<std::string> args;
    std::string named;
  };
  const std::vector<Case> cases{
      {{"submit", "F11", "--phase", "400"}, "--phase = 400"},
      {{"runs", "--state", "sleeping"}, "--state = sleeping"},
      {{"runs", "--batch", "x"}, "--batch = \"x\""},
      {{"show", "-3"}, "ID = \"-3\""},
      {{"series", "5", "--from", "10", "--to", "5"}, "--to = 5"},
      {{"series", "5", "--channels", "eta.WG1,,surge"}, "--channels"},
      {{"batch", "--matrix", "paper", "--sweep", "steepness=1,-2"}, "--sweep"},
      {{"batch", "--matrix", "mine"}, "--matrix = mine"},
      {{"submit", "--spec", "/nonexistent/spec.json"}, "--spec = /nonexistent/spec.json"},
      {{"upload", "/nonexistent.csv", "--phase", "0", "--label", "L"}, "/nonexistent.csv"},
      {{"upload", "x.csv", "--phase", "360", "--label", "L"}, "--phase = 360"},
      {{"--token-file", "/nonexistent/token", "runs"}, "--token-file = /nonexistent/token"},
      {{"--server", "nocolon", "runs"}, "--server = \"nocolon\""},
  };
  for (const auto& c : cases) {
    const auto result = run(c.args);
    EXPECT_EQ(result.code, 3) << c.args[0] << " " << result.err;
    EXPECT_NE(result.err.find(c.named), std::string::npos) << result.err;
    EXPECT_EQ(result.out, "");
  }
}

TEST(CliArgs, BatchFilesAreCheckedFieldByField) {
  basintwin::testing::TempDir dir;
  auto message_of = [&](const std::string& text) {
    const auto file = dir / "batch.json";
    std::ofstream(file) << text;
    const auto result = run({"--server", "127.0.0.1:1", "batch", "--file", file.string()});
    EXPECT_EQ(result.code, 3) << result.err;
    return result.err;
  };
  EXPECT_NE(message_of(R"({"cases": ["F11"], "colour": "blue"})").find("colour"),
            std::string::npos);
  EXPECT_NE(message_of(R"({"cases": [42]})").find("cases[0] = 42"), std::string::npos);
  EXPECT_NE(message_of(R"({"cases": []})").find("cases"), std::string::npos);
  EXPECT_NE(message_of(R"({"cases": [{}], "sweep": {"gamma": [3]}})").find("--sweep"),
            std::string::npos);
  EXPECT_NE(message_of("[1, 2").find("is not valid JSON"), std::string::npos);
  EXPECT_EQ(run({"batch", "--file", "/nonexistent/b.json"}).code, 3);
}

TEST(CliArgs, TlsCaMustBeAReadablePemFile) {
  basintwin::testing::TempDir dir;
  std::ofstream(dir / "not-pem.txt") << "hello\n";
  const auto not_pem = run({"--tls-ca", (dir / "not-pem.txt").string(), "runs"});
  EXPECT_EQ(not_pem.code, 3);
  EXPECT_NE(not_pem.err.find("must be a PEM file"), std::string::npos) << not_pem.err;
  const auto missing = run({"--tls-ca", (dir / "missing.pem").string(), "runs"});
  EXPECT_EQ(missing.code, 3);
  EXPECT_NE(missing.err.find("cannot read the file"), std::string::npos) << missing.err;
}

TEST(CliArgs, ParsersAcceptWhatTheyDocument) {
  EXPECT_EQ(parse_channel_list("--channels", "eta.WG1, surge"),
            (std::vector<std::string>{"eta.WG1", "surge"}));
  EXPECT_EQ(parse_run_state("Running"), v1::RUN_STATE_RUNNING);
  const auto sweep = parse_sweep("steepness=1,1.2,1.44");
  EXPECT_EQ(sweep.parameter, SweepAxis::Parameter::kSteepness);
  EXPECT_EQ(sweep.values, (std::vector<double>{1.0, 1.2, 1.44}));
  EXPECT_EQ(parse_sweep("spreading=0,20").values, (std::vector<double>{0.0, 20.0}));
  EXPECT_THROW(parse_sweep("spreading=95"), CliError);
  EXPECT_THROW(parse_sweep("gamma=3"), CliError);
  EXPECT_EQ(parse_id("ID", "42"), 42);
  EXPECT_THROW(parse_id("ID", "0"), CliError);
  EXPECT_THROW(parse_number("--from", "1e999"), CliError);
}

TEST(CliStatus, ExitCodesAreDistinctAndBelow100) {
  std::set<int> codes;
  for (const ExitCode code :
       {ExitCode::kSuccess, ExitCode::kError, ExitCode::kUsage, ExitCode::kInvalidArgument,
        ExitCode::kNotFound, ExitCode::kUnavailable, ExitCode::kRunFailed, ExitCode::kRunCancelled,
        ExitCode::kNotReady, ExitCode::kUnauthenticated, ExitCode::kResourceExhausted,
        ExitCode::kTimeout}) {
    EXPECT_LT(to_int(code), 100);
    EXPECT_TRUE(codes.insert(to_int(code)).second) << to_int(code);
  }
}

TEST(CliStatus, MapsEachStatusToItsCodeAndASentence) {
  using grpc::StatusCode;
  const std::vector<std::pair<StatusCode, ExitCode>> expected{
      {StatusCode::INVALID_ARGUMENT, ExitCode::kInvalidArgument},
      {StatusCode::NOT_FOUND, ExitCode::kNotFound},
      {StatusCode::UNAVAILABLE, ExitCode::kUnavailable},
      {StatusCode::FAILED_PRECONDITION, ExitCode::kNotReady},
      {StatusCode::UNAUTHENTICATED, ExitCode::kUnauthenticated},
      {StatusCode::RESOURCE_EXHAUSTED, ExitCode::kResourceExhausted},
      {StatusCode::DEADLINE_EXCEEDED, ExitCode::kTimeout},
      {StatusCode::INTERNAL, ExitCode::kError},
      {StatusCode::UNIMPLEMENTED, ExitCode::kError}};
  for (const auto& [status, code] : expected) {
    const auto report = describe_status(grpc::Status(status, "detail"), "h:1", 30, "listing runs");
    EXPECT_EQ(report.code, code) << static_cast<int>(status);
    EXPECT_FALSE(report.message.empty());
    EXPECT_EQ(report.message.back(), '.') << report.message;
  }
  // The server's own message (field, value, allowed) is passed through for bad input.
  EXPECT_EQ(describe_status(
                grpc::Status(StatusCode::INVALID_ARGUMENT, "wave.tp = -1: must be in (0, 30]"),
                "h:1", 30, "submitting")
                .message,
            "wave.tp = -1: must be in (0, 30].");
}

// The field travels typed (google.rpc.BadRequest in the status details, as the server's
// status mapping sends it): the report carries it, and names it where the message does not.
TEST(CliStatus, TheTypedFieldIsReadFromTheStatusDetails) {
  auto with_field = [](const std::string& message, const std::string& field) {
    google::rpc::BadRequest bad_request;
    bad_request.add_field_violations()->set_field(field);
    google::rpc::Status details;
    details.set_code(static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
    details.set_message(message);
    details.add_details()->PackFrom(bad_request);
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message, details.SerializeAsString());
  };
  const auto named = describe_status(with_field("wave.tp = -1: must be in (0, 30]", "wave.tp"),
                                     "h:1", 30, "submitting");
  EXPECT_EQ(named.field, "wave.tp");
  EXPECT_EQ(named.message, "wave.tp = -1: must be in (0, 30].");
  const auto unnamed = describe_status(with_field("the engine refused the spec", "spec_json"),
                                       "h:1", 30, "submitting");
  EXPECT_EQ(unnamed.field, "spec_json");
  EXPECT_EQ(unnamed.message, "the engine refused the spec. (field: spec_json)");
  EXPECT_EQ(field_of(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "x")), "");
  EXPECT_EQ(field_of(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "x", "not a proto \xff")),
            "");
}

TEST(CliStatus, ConnectionRefusedIsOneSentenceWithoutGrpcInternals) {
  const auto report = describe_status(
      grpc::Status(grpc::StatusCode::UNAVAILABLE,
                   "failed to connect to all addresses; last error: UNKNOWN: ipv4:127.0.0.1:1: "
                   "Failed to connect to remote host: Connection refused"),
      "127.0.0.1:1", 30, "listing runs");
  EXPECT_EQ(report.code, ExitCode::kUnavailable);
  EXPECT_NE(report.message.find("no BasinTwin server is answering at 127.0.0.1:1"),
            std::string::npos);
  EXPECT_EQ(report.message.find("ipv4"), std::string::npos);
  EXPECT_EQ(report.message.find("last error"), std::string::npos);
}

TEST(CliStatus, NothingListeningGivesExitCode5AndOneLine) {
  // Port 1 (tcpmux) is privileged and unused on test machines: the connection is refused.
  const auto result = run({"--server", "127.0.0.1:1", "--timeout", "10", "runs"});
  EXPECT_EQ(result.code, 5) << result.err;
  EXPECT_EQ(result.out, "");
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_NE(result.err.find("no BasinTwin server is answering at 127.0.0.1:1"), std::string::npos);
}

// `basintwin calibrate` sends {"csv": PATH} records inline (the server reads no client
// files): every one, at any depth, PATH relative to the spec's folder; an unreadable file is
// exit 3 naming the field; --out without --wait is refused.
TEST(CliArgs, CalibrateInlinesCsvRecordsNamingTheFieldOfAMissingOne) {
  basintwin::testing::TempDir dir;
  std::ofstream(dir / "crest.csv") << "time,surge\n0,0.1\n0.1,0.2\n";
  const nlohmann::json spec{
      {"targets",
       {{{"measured", {{"crest", {{"csv", "crest.csv"}}}, {"trough", {{"run", 4}}}}}},
        {{"measured", {{"csv", (dir / "crest.csv").string()}}}}}}};
  const auto inlined = inline_calibration_files(spec, dir.path().string());
  EXPECT_EQ(inlined["targets"][0]["measured"]["crest"]["csv_text"], "time,surge\n0,0.1\n0.1,0.2\n");
  EXPECT_FALSE(inlined["targets"][0]["measured"]["crest"].contains("csv"));
  EXPECT_EQ(inlined["targets"][0]["measured"]["trough"]["run"], 4);
  EXPECT_EQ(inlined["targets"][1]["measured"]["csv_text"], "time,surge\n0,0.1\n0.1,0.2\n");
  nlohmann::json missing{{"targets", {{{"measured", {{"csv", "nope.csv"}}}}}}};
  try {
    inline_calibration_files(missing, dir.path().string());
    ADD_FAILURE() << "a missing file was accepted";
  } catch (const CliError& e) {
    EXPECT_EQ(e.code(), ExitCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("targets[0].measured.csv"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "cal.json") << "{}";
  const auto r = run({"calibrate", (dir / "cal.json").string(), "--out", "x"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace basintwin::cli
