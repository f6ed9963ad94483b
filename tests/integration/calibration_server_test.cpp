// Calibrations as server jobs, against the real basintwin-server on loopback (gRPC
// basintwin.v1.Calibrations, the HTTP gateway's /api/v1/calibrations, the basintwin CLI):
//  - the synthetic recovery of calibration_fit_test (four parameters of the test spar, heave
//    and pitch decays simulated with the perturbed values plus seeded noise) submitted,
//    watched per iteration to SUCCEEDED, listed, and read back: every parameter within 1 % of
//    the truth (the bound; source of truth: the engine itself) and inside 3 standard
//    deviations; the same fit followed over the HTTP event stream (/api/v1/events?calibration=
//    ID) ends in the same final record; a case naming the fitted floater runs, also after a
//    restart;
//  - a record target naming an uploaded measured run by id ({"run": ID}) recovers the plate
//    drag within 1 %; the CLI's `calibrate --wait --out` sends a CSV record inline;
//  - cancel during a fit ends CANCELLED within 5 s;
//  - bad specs are refused naming the field, over gRPC and over HTTP;
//  - kill -9 during a fit: after the restart the fit starts again from the beginning and
//    SUCCEEDS (attempts 2);
//  - serve --floaters DIR: a case names a floater of the folder (and validates); a
//    calibration whose fitted floater would take that id is refused naming calibrated_id.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <boost/beast/http/verb.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <iterator>
#include <thread>

#include "basintwin/v1/calibration.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "server/calibration/test_floaters.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/http_client.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;
namespace ct = basintwin::calibration::testing;
namespace v1 = basintwin::v1;
namespace http = boost::beast::http;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

// The recovery bound, and coverage of the truth by 3 standard deviations.
constexpr double kRecoveryTolerance = 0.01;
constexpr double kCoverageSigmas = 3.0;

using bt::http_request;
using bt::HttpReply;

class CalibrationServer : public bt::TempDirTest {
 protected:
  void start(std::vector<std::string> extra = {}, int port = 0) {
    http_port_ = http_port_ ? http_port_ : bt::free_loopback_port();
    std::vector<std::string> args{"serve",
                                  "--data-dir",
                                  data_dir(),
                                  "--grpc-listen",
                                  "127.0.0.1:{port}",
                                  "--http-listen",
                                  "127.0.0.1:" + std::to_string(http_port_),
                                  "--workers",
                                  "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<bt::ServerProcess>(
        bt::project_binary("basintwin-server"), args,
        temp_path() / ("server" + std::to_string(++starts_) + ".log"), 60s, port);
    ASSERT_TRUE(server_->wait_for_log("gateway on")) << server_->log();
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    calibrations_ = v1::Calibrations::NewStub(channel_);
    runs_ = v1::Runs::NewStub(channel_);
  }
  void TearDown() override {
    if (server_) {
      if (HasFailure()) std::cerr << "server log:\n" << server_->log();
      server_->stop();
    }
  }
  std::string data_dir() const { return (temp_path() / "data").string(); }
  std::unique_ptr<grpc::ClientContext> context(std::chrono::seconds deadline = 30s) {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + deadline);
    return c;
  }
  v1::Calibration submit(const json& spec, grpc::Status* status_out = nullptr) {
    v1::SubmitCalibrationRequest request;
    request.set_spec_json(spec.dump());
    v1::Calibration c;
    const auto status = calibrations_->Submit(context().get(), request, &c);
    if (status_out) {
      *status_out = status;
    } else {
      EXPECT_TRUE(status.ok()) << status.error_message();
    }
    return c;
  }
  v1::Calibration get(std::int64_t id, bool details = false) {
    v1::GetCalibrationRequest request;
    request.set_id(id);
    request.set_details(details);
    v1::Calibration c;
    const auto status = calibrations_->Get(context().get(), request, &c);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return c;
  }
  // Follows Watch to the final state, calling back with every record.
  v1::Calibration watch(std::int64_t id,
                        const std::function<void(const v1::Calibration&)>& each = {}) {
    v1::WatchCalibrationRequest request;
    request.set_id(id);
    auto ctx = context(300s);
    auto reader = calibrations_->Watch(ctx.get(), request);
    v1::Calibration c;
    while (reader->Read(&c)) {
      if (each) each(c);
      if (c.state() >= v1::RUN_STATE_SUCCEEDED) break;
    }
    ctx->TryCancel();
    reader->Finish();
    return c;
  }
  // Waits (polling Get) until the calibration has done at least `runs` engine runs.
  bool wait_for_runs(std::int64_t id, int runs, std::chrono::seconds limit = 120s) {
    const auto give_up = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < give_up) {
      const auto c = get(id);
      if (c.state() == v1::RUN_STATE_RUNNING && c.progress().engine_runs() >= runs) return true;
      if (c.state() >= v1::RUN_STATE_SUCCEEDED) return false;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  // Submits a case and follows its run to the end.
  v1::Run run_case(const json& spec) {
    v1::SubmitRunRequest request;
    request.set_spec_json(spec.dump());
    v1::SubmitResponse submitted;
    const auto status = runs_->SubmitRun(context().get(), request, &submitted);
    EXPECT_TRUE(status.ok()) << status.error_message();
    if (!status.ok() || submitted.runs_size() == 0) return {};
    v1::WatchRunRequest watch;
    watch.set_run_id(submitted.runs(0).id());
    auto ctx = context(120s);
    auto reader = runs_->WatchRun(ctx.get(), watch);
    v1::Run run;
    while (reader->Read(&run)) {
      if (run.state() >= v1::RUN_STATE_SUCCEEDED) break;
    }
    ctx->TryCancel();
    reader->Finish();
    return run;
  }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(temp_path() / name) << text;
  }
  std::string read(const std::filesystem::path& file) {
    std::ifstream in(file);
    return {std::istreambuf_iterator<char>(in), {}};
  }

  int http_port_ = 0;
  int starts_ = 0;
  std::unique_ptr<bt::ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Calibrations::Stub> calibrations_;
  std::unique_ptr<v1::Runs::Stub> runs_;
};

// The recovery study of calibration_fit_test with its four parameters: within 1 % and
// covered by 3 sigma.
void expect_recovered(const json& result) {
  const ct::RecoveryTruth t;
  const double truth[] = {t.plate_cd, t.b_heave, t.b_pitch, t.cog_z};
  ASSERT_EQ(result["parameters"].size(), 4u);
  EXPECT_EQ(result["termination"], "CONVERGENCE") << result["message"];
  for (std::size_t j = 0; j < 4; ++j) {
    const json& p = result["parameters"][j];
    SCOPED_TRACE(p["path"].get<std::string>());
    const double fit = p["final"].get<double>();
    EXPECT_CLOSE(fit, truth[j], kRecoveryTolerance, 0.0);
    ASSERT_TRUE(p["std_dev"].is_number());
    EXPECT_LT(std::abs(fit - truth[j]), kCoverageSigmas * p["std_dev"].get<double>());
  }
}

TEST_F(CalibrationServer, ASyntheticRecoveryIsWatchedToSucceededListedAndItsFloaterRuns) {
  start();
  const auto submitted = submit(ct::recovery_spec(20.0, 10.0, 1e-4, 0.02));
  EXPECT_EQ(submitted.state(), v1::RUN_STATE_QUEUED);
  EXPECT_EQ(submitted.calibrated_floater(), "test-spar-cal");
  // The same fit followed over the HTTP event stream (the dashboard's calibration page):
  // opened before the gRPC watch, read after it.
  bt::EventStream stream(http_port_,
                         "/api/v1/events?calibration=" + std::to_string(submitted.id()));
  std::vector<v1::CalibrationProgress> iterations;
  bool saw_running = false;
  const auto t0 = std::chrono::steady_clock::now();
  const auto last = watch(submitted.id(), [&](const v1::Calibration& c) {
    saw_running = saw_running || c.state() == v1::RUN_STATE_RUNNING;
    if (c.progress().stage() == "iterating" &&
        (iterations.empty() || iterations.back().iteration() != c.progress().iteration())) {
      iterations.push_back(c.progress());
    }
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("recovery fit through the server: %.1f s, %d iterations seen\n", wall,
              static_cast<int>(iterations.size()));
  ASSERT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << last.error();
  EXPECT_TRUE(saw_running);
  // Progress per iteration: iteration 0 (the start) then at least one more, the cost falling,
  // a trust region, and the runs counted against what an iteration needs.
  ASSERT_GE(iterations.size(), 2u);
  EXPECT_EQ(iterations.front().iteration(), 0);
  EXPECT_LT(iterations.back().cost(), iterations.front().cost());
  EXPECT_GT(iterations.back().trust_region_radius(), 0.0);
  EXPECT_EQ(iterations.back().engine_runs_per_iteration(), (2 * 4 + 1) * 3);
  EXPECT_GT(iterations.back().engine_runs(), 3);
  EXPECT_EQ(last.progress().stage(), "done");
  EXPECT_EQ(last.progress().termination(), "CONVERGENCE");

  // The stream: the record at once, then its changes, to the same final record, without
  // details (the gateway's JSON of basintwin.v1.Calibration; int64 as strings).
  ASSERT_TRUE(stream.read_until([](const std::string& text) {
    return text.find("\"state\":\"RUN_STATE_SUCCEEDED\"") != std::string::npos;
  })) << stream.text();
  const auto streamed = stream.events("calibration");
  ASSERT_GE(streamed.size(), 2u) << stream.text();
  const auto engine_runs = [](const json& event) {
    return std::stoll(event["progress"]["engineRuns"].get<std::string>());
  };
  for (std::size_t i = 0; i < streamed.size(); ++i) {
    EXPECT_EQ(streamed[i]["id"], std::to_string(submitted.id()));
    if (i > 0) {
      EXPECT_GE(engine_runs(streamed[i]), engine_runs(streamed[i - 1])) << i;
    }
  }
  EXPECT_EQ(streamed.back()["state"], "RUN_STATE_SUCCEEDED");
  EXPECT_EQ(streamed.back()["progress"]["termination"], "CONVERGENCE");
  EXPECT_EQ(engine_runs(streamed.back()), last.progress().engine_runs());
  EXPECT_EQ(streamed.back().value("resultJson", ""), "");
  // An unknown or malformed id is refused before the stream starts, naming the field.
  const auto unknown = http_request(http_port_, http::verb::get, "/api/v1/events?calibration=999");
  EXPECT_EQ(unknown.status, 404) << unknown.body;
  const auto malformed = http_request(http_port_, http::verb::get, "/api/v1/events?calibration=x");
  EXPECT_EQ(malformed.status, 400) << malformed.body;
  EXPECT_EQ(malformed.parsed().value("field", ""), "calibration") << malformed.body;

  const auto full = get(submitted.id(), true);
  const json result = json::parse(full.result_json());
  expect_recovered(result);
  EXPECT_EQ(json::parse(full.history_json()).size(), result["iterations"].get<std::size_t>() + 1);
  const json curves = json::parse(full.curves_json());
  ASSERT_EQ(curves.size(), 3u);  // one series per record target
  EXPECT_EQ(curves[0]["series"], "heave");
  EXPECT_EQ(curves[0]["measured"].size(), curves[0]["after"].size());
  EXPECT_EQ(json::parse(full.floater_json())["id"], "test-spar-cal");

  // Listed, over gRPC and HTTP.
  v1::ListCalibrationsResponse list;
  ASSERT_TRUE(calibrations_->List(context().get(), {}, &list).ok());
  ASSERT_EQ(list.calibrations_size(), 1);
  EXPECT_EQ(list.calibrations(0).id(), submitted.id());
  const auto listed = http_request(http_port_, http::verb::get, "/api/v1/calibrations");
  ASSERT_EQ(listed.status, 200) << listed.body;
  EXPECT_EQ(listed.parsed()["calibrations"][0]["state"], "RUN_STATE_SUCCEEDED");
  const auto one =
      http_request(http_port_, http::verb::get,
                   "/api/v1/calibrations/" + std::to_string(submitted.id()) + "?details=true");
  ASSERT_EQ(one.status, 200) << one.body;
  EXPECT_EQ(json::parse(one.parsed()["resultJson"].get<std::string>())["termination"],
            "CONVERGENCE");

  // The fitted floater is a floater of this server: a case names it, also after a restart.
  json check = ct::decay_case("check", {{"heave", 0.05}}, 5.0, 10.0);
  check["floater"] = "test-spar-cal";
  EXPECT_EQ(run_case(check).state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_TRUE(std::filesystem::exists(temp_path() / "data" / "floaters" / "test-spar-cal.json"));
  EXPECT_EQ(server_->stop(), 0);
  start();
  check["name"] = "check-after-restart";
  EXPECT_EQ(run_case(check).state(), v1::RUN_STATE_SUCCEEDED);
  // A second fit of the same floater id is refused, naming the field.
  grpc::Status status;
  submit(ct::recovery_spec(20.0, 10.0, 1e-4, 0.02), &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("calibrated_id"), std::string::npos)
      << status.error_message();
}

TEST_F(CalibrationServer, ARecordTargetNamesAnUploadedRunAndTheCliInlinesCsv) {
  start();
  // The measurement: the truth spar (plate drag 5.5) in a heave decay, simulated offline and
  // uploaded as a measured run.
  json measured_case = ct::decay_case("heave-decay", {{"heave", 0.08}}, 15.0, 10.0);
  measured_case["floater"] = ct::spar(5.5);
  write("measured-case.json", measured_case.dump());
  const auto sim =
      bt::run_process(bt::project_binary("basintwin-server"),
                      {"simulate", "--spec", (temp_path() / "measured-case.json").string(), "--out",
                       (temp_path() / "heave.csv").string()});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string csv = read(temp_path() / "heave.csv");
  const auto uploaded =
      http_request(http_port_, http::verb::post, "/api/v1/uploads?case=basin-decay&phase=0", csv,
                   {"", "text/csv"});
  ASSERT_EQ(uploaded.status, 200) << uploaded.body;
  const std::int64_t run_id = std::stoll(uploaded.parsed()["run"]["id"].get<std::string>());

  auto spec_with = [](const json& measured, const std::string& id) {
    return json{{"name", "decay fit"},
                {"floater", ct::spar(4.0)},
                {"calibrated_id", id},
                {"parameters",
                 {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 1.0}, {"upper", 12.0}}}},
                {"targets",
                 {{{"name", "heave decay"},
                   {"type", "record"},
                   {"case", ct::decay_case("heave-decay", {{"heave", 0.08}}, 15.0, 10.0)},
                   {"channels", {"heave"}},
                   {"window", {0.0, 15.0}},
                   {"uncertainty", 1e-3},
                   {"measured", measured}}}}};
  };
  const auto c = submit(spec_with({{"run", run_id}}, "spar-from-run"));
  const auto last = watch(c.id());
  ASSERT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << last.error();
  const json result = json::parse(get(c.id(), true).result_json());
  EXPECT_CLOSE(result["parameters"][0]["final"].get<double>(), 5.5, kRecoveryTolerance, 0.0);

  // The CLI: the same fit from the CSV file next to the spec, sent inline.
  write("cal.json", spec_with({{"csv", "heave.csv"}}, "spar-from-csv").dump(2));
  const auto cli = bt::run_process(
      bt::project_binary("basintwin"),
      {"--server", server_->address(), "calibrate", (temp_path() / "cal.json").string(), "--wait",
       "--out", (temp_path() / "cli-out").string()});
  ASSERT_EQ(cli.exit_code, 0) << cli.out << cli.err;
  EXPECT_NE(cli.err.find("iteration 1/"), std::string::npos) << cli.err;
  EXPECT_NE(cli.out.find("heave_plates[plate].axial_cd"), std::string::npos) << cli.out;
  const json cli_result = json::parse(read(temp_path() / "cli-out" / "result.json"));
  EXPECT_CLOSE(cli_result["parameters"][0]["final"].get<double>(), 5.5, kRecoveryTolerance, 0.0);
  EXPECT_TRUE(std::filesystem::exists(temp_path() / "cli-out" / "spar-from-csv.json"));
  EXPECT_TRUE(std::filesystem::exists(temp_path() / "cli-out" / "history.csv"));
  const auto listed = bt::run_process(bt::project_binary("basintwin"),
                                      {"--server", server_->address(), "calibrations"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find("spar-from-run"), std::string::npos) << listed.out;
  EXPECT_NE(listed.out.find("spar-from-csv"), std::string::npos) << listed.out;
  const auto floater =
      bt::run_process(bt::project_binary("basintwin"),
                      {"--server", server_->address(), "calibration", std::to_string(c.id()),
                       "--floater-out", (temp_path() / "fitted.json").string()});
  ASSERT_EQ(floater.exit_code, 0) << floater.err;
  EXPECT_EQ(json::parse(read(temp_path() / "fitted.json"))["id"], "spar-from-run");
}

// A fit long enough to cancel or kill in the middle: the recovery study on 300 s decays
// (each engine run some tenths of a second, 27 of them per iteration).
json long_fit() { return ct::recovery_spec(300.0, 10.0, 1e-4, 0.02); }

TEST_F(CalibrationServer, CancelDuringAFitEndsCancelledQuickly) {
  start();
  const auto c = submit(long_fit());
  ASSERT_TRUE(wait_for_runs(c.id(), 4));
  const auto t0 = std::chrono::steady_clock::now();
  v1::CancelCalibrationRequest cancel;
  cancel.set_id(c.id());
  v1::Calibration answer;
  ASSERT_TRUE(calibrations_->Cancel(context().get(), cancel, &answer).ok());
  const auto last = watch(c.id());
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("cancel during a fit: CANCELLED after %.2f s\n", took);
  EXPECT_EQ(last.state(), v1::RUN_STATE_CANCELLED) << last.error();
  EXPECT_LT(took, 5.0);
  EXPECT_NE(last.error().find("cancelled"), std::string::npos) << last.error();
  // Ended: a second cancel is FAILED_PRECONDITION, over HTTP 409 or the like (not 200).
  const auto again = http_request(http_port_, http::verb::post,
                                  "/api/v1/calibrations/" + std::to_string(c.id()) + ":cancel");
  EXPECT_NE(again.status, 200) << again.body;
}

TEST_F(CalibrationServer, BadSpecsAreRefusedNamingTheField) {
  start();
  json spec = ct::recovery_spec(20.0, 10.0, 1e-4, 0.02);
  spec["parameters"][0]["path"] = "heave_plates[plate].cdd";
  grpc::Status status;
  submit(spec, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("parameters[0].path"), std::string::npos)
      << status.error_message();
  // The same over HTTP: 400 with the field beside the message.
  const auto reply = http_request(http_port_, http::verb::post, "/api/v1/calibrations",
                                  json{{"specJson", spec.dump()}}.dump());
  EXPECT_EQ(reply.status, 400) << reply.body;
  EXPECT_EQ(reply.parsed()["field"], "parameters[0].path") << reply.body;
  // A stored run that does not exist, and a CSV path the server cannot read.
  json missing = ct::recovery_spec(20.0, 10.0, 1e-4, 0.02);
  missing["targets"][0]["measured"] = {{"run", 999}};
  submit(missing, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("targets[0].measured.run"), std::string::npos)
      << status.error_message();
  json file = ct::recovery_spec(20.0, 10.0, 1e-4, 0.02);
  file["targets"][1]["measured"] = {{"csv", "decay.csv"}};
  const auto http_file = http_request(http_port_, http::verb::post, "/api/v1/calibrations",
                                      json{{"specJson", file.dump()}}.dump());
  EXPECT_EQ(http_file.status, 400) << http_file.body;
  EXPECT_EQ(http_file.parsed()["field"], "targets[1].measured.csv") << http_file.body;
  EXPECT_NE(http_file.body.find("csv_text"), std::string::npos) << http_file.body;
  // Nothing was queued.
  v1::ListCalibrationsResponse list;
  ASSERT_TRUE(calibrations_->List(context().get(), {}, &list).ok());
  EXPECT_EQ(list.calibrations_size(), 0);
}

TEST_F(CalibrationServer, AKillDuringAFitStartsItAgainAfterTheRestart) {
  start();
  const auto c = submit(ct::recovery_spec(60.0, 10.0, 1e-4, 0.02));
  ASSERT_TRUE(wait_for_runs(c.id(), 4));
  const int port = server_->port();
  server_->kill_now();
  start({}, port);
  const auto last = watch(c.id());
  ASSERT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << last.error();
  EXPECT_EQ(last.attempts(), 2);
  expect_recovered(json::parse(get(c.id(), true).result_json()));
  EXPECT_TRUE(server_->wait_for_log("interrupted by a stop of the server"));
}

TEST_F(CalibrationServer, ServeFloatersNamesAFolderFloaterAndRefusesItsIdForAFit) {
  std::filesystem::create_directories(temp_path() / "floaters");
  json folder_floater = ct::spar(4.5);
  folder_floater["id"] = "spar-folder";
  write("floaters/spar-folder.json", folder_floater.dump(2));
  start({"--floaters", (temp_path() / "floaters").string()});
  json check = ct::decay_case("folder-check", {{"heave", 0.05}}, 5.0, 10.0);
  check["floater"] = "spar-folder";
  EXPECT_EQ(run_case(check).state(), v1::RUN_STATE_SUCCEEDED);
  // The catalogue's validation knows the folder's floater too (HTTP /api/v1/cases:validate).
  const auto validated = http_request(http_port_, http::verb::post, "/api/v1/cases:validate",
                                      json{{"specJson", check.dump()}}.dump());
  EXPECT_EQ(validated.status, 200) << validated.body;
  EXPECT_NE(validated.body.find("spar-folder"), std::string::npos) << validated.body;
  json spec = ct::recovery_spec(20.0, 10.0, 1e-4, 0.02);
  spec["calibrated_id"] = "spar-folder";
  grpc::Status status;
  submit(spec, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("calibrated_id"), std::string::npos)
      << status.error_message();
  EXPECT_NE(status.error_message().find("--floaters"), std::string::npos) << status.error_message();
  // A calibration may start from the folder's floater by id.
  json from_folder = ct::recovery_spec(20.0, 10.0, 1e-4, 0.02);
  from_folder["floater"] = "spar-folder";
  from_folder["calibrated_id"] = "spar-folder-cal";
  const auto c = submit(from_folder);
  EXPECT_EQ(c.base_floater(), "spar-folder");
  v1::CancelCalibrationRequest cancel;
  cancel.set_id(c.id());
  v1::Calibration answer;
  EXPECT_TRUE(calibrations_->Cancel(context().get(), cancel, &answer).ok());
  EXPECT_EQ(server_->stop(), 0);
  // A folder floater with a built-in's id: the server does not start, naming the file.
  json clash = ct::spar();
  clash["id"] = "tetrasub-1to40";
  write("floaters/clash.json", clash.dump());
  const auto refused =
      bt::run_process(bt::project_binary("basintwin-server"),
                      {"serve", "--data-dir", data_dir(), "--grpc-listen", "127.0.0.1:0",
                       "--floaters", (temp_path() / "floaters").string()});
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("clash.json"), std::string::npos) << refused.err;
  server_.reset();
}

}  // namespace
