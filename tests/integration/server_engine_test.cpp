// The shipped basintwin-server (real engine, real analysis) as a process on loopback, driven
// over gRPC as a client would: the catalogue over CaseCatalog; the F11 crest/trough pair from
// submission through WatchBatch to its streamed series; the stored decomposition equals the
// offline `basintwin-server decompose` of the same streamed runs (to round-off: the same
// analysis code on the same float64 samples, so kSameCodeTolerance); a resubmission is
// answered from the stored result; a bad case is INVALID_ARGUMENT naming the field.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <map>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "engine/io/csv.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;
namespace v1 = basintwin::v1;
using namespace std::chrono_literals;

namespace {

// Parts from the server and from the offline tool come from the same doubles through the
// same code; CSV round trips are exact. Only summation order could differ.
constexpr double kSameCodeTolerance = 1e-12;

class ServerEngine : public bt::TempDirTest {
 protected:
  void SetUp() override {
    server_ = std::make_unique<bt::ServerProcess>(
        bt::project_binary("basintwin-server"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:{port}", "--workers", "2"},
        temp_path() / "server.log");
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    runs_ = v1::Runs::NewStub(channel_);
    catalog_ = v1::CaseCatalog::NewStub(channel_);
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "server log:\n" << server_->log();
    EXPECT_EQ(server_->stop(), 0);
  }

  std::unique_ptr<grpc::ClientContext> context(std::chrono::seconds deadline = 120s) {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + deadline);
    return c;
  }

  std::string case_spec(const std::string& name) {
    v1::GetCaseRequest request;
    request.set_name(name);
    v1::GetCaseResponse response;
    const auto status = catalog_->GetCase(context().get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.spec_json();
  }

  v1::Batch watch_until_done(std::int64_t batch_id) {
    v1::WatchBatchRequest request;
    request.set_batch_id(batch_id);
    auto ctx = context();
    auto reader = runs_->WatchBatch(ctx.get(), request);
    v1::Batch batch;
    while (reader->Read(&batch)) {
      if (batch.state() >= v1::RUN_STATE_SUCCEEDED) break;
    }
    ctx->TryCancel();
    reader->Finish();
    return batch;
  }

  // Every channel of a stream, keyed by name.
  template <typename Request, typename Method>
  basintwin::io::TimeSeriesTable stream(Method method, const Request& request) {
    auto ctx = context();
    auto reader = ((*runs_).*method)(ctx.get(), request);
    std::map<std::string, std::vector<double>> data;
    std::vector<std::string> order;
    double start = 0.0, dt = 0.0;
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk)) {
      if (!data.count(chunk.channel())) order.push_back(chunk.channel());
      auto& values = data[chunk.channel()];
      EXPECT_EQ(static_cast<std::size_t>(chunk.first_index()), values.size());
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
      start = chunk.start_time_s();
      dt = chunk.dt_s();
    }
    const auto status = reader->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
    basintwin::io::TimeSeriesTable table;
    for (const auto& name : order) {
      table.channels.push_back(name);
      table.columns.push_back(data[name]);
    }
    if (!order.empty()) {
      for (std::size_t i = 0; i < table.columns.front().size(); ++i)
        table.time.push_back(start + i * dt);
    }
    return table;
  }

  std::unique_ptr<bt::ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Runs::Stub> runs_;
  std::unique_ptr<v1::CaseCatalog::Stub> catalog_;
};

}  // namespace

TEST_F(ServerEngine, CatalogueOverGrpc) {
  v1::ListCasesResponse list;
  ASSERT_TRUE(catalog_->ListCases(context().get(), {}, &list).ok());
  ASSERT_EQ(list.cases_size(), 15);
  EXPECT_EQ(list.cases(11).name(), "F14");
  EXPECT_NEAR(list.cases(11).kp_h(), 2.395, 5e-4);
  v1::GetCaseRequest unknown;
  unknown.set_name("F99");
  v1::GetCaseResponse response;
  const auto status = catalog_->GetCase(context().get(), unknown, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(status.error_message().find("F99"), std::string::npos);
}

TEST_F(ServerEngine, F11PairDecompositionEqualsOfflineDecompose) {
  v1::SubmitPairRequest submit;
  submit.add_base_specs_json(case_spec("F11"));
  v1::SubmitResponse submitted;
  auto status = runs_->SubmitPair(context().get(), submit, &submitted);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(submitted.runs_size(), 2);
  EXPECT_DOUBLE_EQ(submitted.runs(1).phase_deg(), 180.0);

  const v1::Batch done = watch_until_done(submitted.batch().id());
  ASSERT_EQ(done.state(), v1::RUN_STATE_SUCCEEDED);

  // The two runs' series, as a client downloads them, written as the offline tool reads them.
  std::vector<std::filesystem::path> files;
  for (int i = 0; i < 2; ++i) {
    v1::StreamSeriesRequest request;
    request.set_run_id(submitted.runs(i).id());
    request.mutable_selection()->add_channels("eta.WG9");
    request.mutable_selection()->add_channels("eta.WG3");
    const auto table = stream(&v1::Runs::Stub::StreamSeries, request);
    ASSERT_EQ(table.channels.size(), 2u);
    ASSERT_EQ(table.size(), 12001u);
    files.push_back(temp_path() / ("run" + std::to_string(i) + ".csv"));
    basintwin::io::write_csv(files.back(), table);
  }
  const auto offline_parts = temp_path() / "parts.csv";
  const auto offline =
      bt::run_process(bt::project_binary("basintwin-server"),
                      {"decompose", "--crest", files[0].string(), "--trough", files[1].string(),
                       "--channels", "eta.WG9,eta.WG3", "--out", offline_parts.string()});
  ASSERT_EQ(offline.exit_code, 0) << offline.err;
  const auto expected = basintwin::io::read_csv(offline_parts);

  v1::GetDecompositionRequest get;
  get.set_batch_id(submitted.batch().id());
  v1::Decomposition decomposition;
  status = runs_->GetDecomposition(context().get(), get, &decomposition);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(decomposition.state(), v1::DECOMPOSITION_STATE_SUCCEEDED);
  EXPECT_GT(decomposition.summary().channels_size(), 0);

  v1::StreamDecompositionRequest parts_request;
  parts_request.set_batch_id(submitted.batch().id());
  for (const auto& name : expected.channels) parts_request.mutable_selection()->add_channels(name);
  const auto served = stream(&v1::Runs::Stub::StreamDecomposition, parts_request);
  ASSERT_EQ(served.channels, expected.channels);
  // The server decomposed every channel with the cut-off from the first wave gauge (WG1);
  // the offline run above chose it from WG9. Both take fp from the odd spectrum of the same
  // group, which peaks in the same bin, so the filters agree.
  for (std::size_t c = 0; c < expected.channels.size(); ++c) {
    SCOPED_TRACE(expected.channels[c]);
    EXPECT_TRUE(
        bt::ArraysClose(served.columns[c], expected.columns[c], {0.0, kSameCodeTolerance, 0.0}));
  }

  // The same pair again is answered from the stored results.
  v1::SubmitResponse again;
  ASSERT_TRUE(runs_->SubmitPair(context().get(), submit, &again).ok());
  EXPECT_EQ(again.reused_runs(), 2);
}

// JSON has no NaN, Infinity or 1e400, so the server's JSON reader refuses the text; the
// engine's case reader still names the field (docs/cases.md, "Errors").
TEST_F(ServerEngine, ANonFiniteNumberInTheSpecTextNamesItsField) {
  nlohmann::json spec = nlohmann::json::parse(case_spec("F14"));
  spec["wave"]["tp"] = "NOT_A_NUMBER";
  for (const std::string literal : {"NaN", "1e400"}) {
    std::string text = spec.dump();
    text.replace(text.find("\"NOT_A_NUMBER\""), 14, literal);
    v1::SubmitRunRequest request;
    request.set_spec_json(text);
    v1::SubmitResponse response;
    const auto status = runs_->SubmitRun(context().get(), request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << literal;
    EXPECT_NE(status.error_message().find("wave.tp"), std::string::npos)
        << literal << ": " << status.error_message();
    v1::SubmitPairRequest pair;
    pair.add_base_specs_json(text);
    const auto pair_status = runs_->SubmitPair(context().get(), pair, &response);
    EXPECT_EQ(pair_status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << literal;
    EXPECT_NE(pair_status.error_message().find("base_specs_json[0]: "), std::string::npos)
        << pair_status.error_message();
    EXPECT_NE(pair_status.error_message().find("wave.tp"), std::string::npos)
        << pair_status.error_message();
  }
  // Text that is not JSON in another way keeps the JSON reader's message.
  v1::SubmitRunRequest broken;
  broken.set_spec_json("{\"name\": ");
  v1::SubmitResponse response;
  const auto status = runs_->SubmitRun(context().get(), broken, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("must be a JSON object"), std::string::npos)
      << status.error_message();
  v1::ListRunsResponse runs;
  ASSERT_TRUE(runs_->ListRuns(context().get(), {}, &runs).ok());
  EXPECT_EQ(runs.runs_size(), 0);
}

TEST_F(ServerEngine, BadCaseIsInvalidArgumentNamingTheField) {
  nlohmann::json spec = nlohmann::json::parse(case_spec("F14"));
  spec["wave"]["tp"] = -2.0;
  v1::SubmitRunRequest request;
  request.set_spec_json(spec.dump());
  v1::SubmitResponse response;
  const auto status = runs_->SubmitRun(context().get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("wave.tp = -2"), std::string::npos)
      << status.error_message();
  // Nothing was stored.
  v1::ListRunsResponse runs;
  ASSERT_TRUE(runs_->ListRuns(context().get(), {}, &runs).ok());
  EXPECT_EQ(runs.runs_size(), 0);
}
