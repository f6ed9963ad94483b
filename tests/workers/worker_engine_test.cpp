// The shipped basintwin-server with its real engine: the F11 crest case (shortened to 10 s,
// focus at 5 s) run by `basintwin-server worker --run ID` against a server with --executor
// workers stores channels bit-identical to the same case run by a server's local executor:
// the same names in the same order, the same start, dt and checksums, every sample equal as
// a bit pattern, and the same engine version. (Same engine code on the same canonical spec:
// nothing may differ, so there is no tolerance.)
#include <nlohmann/json.hpp>

#include <bit>
#include <map>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "tests/workers/worker_fixture.hpp"

namespace bt = basintwin::testing;
namespace v1 = basintwin::v1;
using namespace std::chrono_literals;

namespace {

struct Series {
  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, std::pair<double, double>> start_dt;
};

Series stream_all(v1::Runs::Stub& runs, std::int64_t run_id) {
  v1::StreamSeriesRequest request;
  request.set_run_id(run_id);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 60s);
  auto reader = runs.StreamSeries(&context, request);
  Series series;
  v1::SeriesChunk chunk;
  while (reader->Read(&chunk)) {
    if (!series.values.count(chunk.channel())) series.order.push_back(chunk.channel());
    auto& values = series.values[chunk.channel()];
    EXPECT_EQ(static_cast<std::size_t>(chunk.first_index()), values.size());
    values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    series.start_dt[chunk.channel()] = {chunk.start_time_s(), chunk.dt_s()};
  }
  const auto status = reader->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  return series;
}

class WorkerEngine : public bt::WorkerFixture {};

TEST_F(WorkerEngine, AWorkerRunStoresTheSameChannelsAsTheLocalExecutor) {
  // The reference: a server running F11 on its own local executor.
  bt::ServerProcess local(bt::project_binary("basintwin-server"),
                          {"serve", "--data-dir", (temp_path() / "local").string(), "--grpc-listen",
                           "127.0.0.1:{port}"},
                          temp_path() / "local.log");
  auto local_channel = grpc::CreateChannel(local.address(), grpc::InsecureChannelCredentials());
  auto local_runs = v1::Runs::NewStub(local_channel);
  auto catalog = v1::CaseCatalog::NewStub(local_channel);
  v1::GetCaseRequest get_case;
  get_case.set_name("F11");
  v1::GetCaseResponse f11;
  ASSERT_TRUE(catalog->GetCase(context().get(), get_case, &f11).ok());
  nlohmann::json spec = nlohmann::json::parse(f11.spec_json());
  spec["duration"] = 10.0;
  spec["wave"]["focus_time"] = 5.0;
  v1::SubmitRunRequest submit;
  submit.set_spec_json(spec.dump());
  submit.set_fresh(true);
  v1::SubmitResponse local_submitted;
  ASSERT_TRUE(local_runs->SubmitRun(context().get(), submit, &local_submitted).ok());
  const auto local_id = local_submitted.runs(0).id();

  // The same case on a workers server, run by one `worker --run`.
  start_server("basintwin-server");
  const auto remote_id = submit_run(spec.dump()).runs(0).id();
  auto& worker = start_worker("basintwin-server", {"--run", std::to_string(remote_id)});
  EXPECT_EQ(worker.wait_for(120s), 0) << worker.log();

  v1::GetRunRequest get_run_request;
  get_run_request.set_run_id(local_id);
  v1::Run local_run;
  const auto local_deadline = std::chrono::steady_clock::now() + 120s;
  do {
    local_run = v1::Run();
    ASSERT_TRUE(local_runs->GetRun(context().get(), get_run_request, &local_run).ok());
    if (local_run.state() >= v1::RUN_STATE_SUCCEEDED) break;
    std::this_thread::sleep_for(100ms);
  } while (std::chrono::steady_clock::now() < local_deadline);
  ASSERT_EQ(local_run.state(), v1::RUN_STATE_SUCCEEDED) << local_run.error() << "\n" << local.log();
  const v1::Run remote_run = get_run(remote_id);
  ASSERT_EQ(remote_run.state(), v1::RUN_STATE_SUCCEEDED) << remote_run.error();
  EXPECT_EQ(remote_run.spec_json(), local_run.spec_json());
  EXPECT_EQ(remote_run.engine_version(), local_run.engine_version());
  EXPECT_EQ(remote_run.attempts(), 1);
  EXPECT_FALSE(remote_run.worker().empty());

  v1::ListChannelsRequest list;
  list.set_run_id(local_id);
  v1::ListChannelsResponse local_list;
  ASSERT_TRUE(local_runs->ListChannels(context().get(), list, &local_list).ok());
  list.set_run_id(remote_id);
  v1::ListChannelsResponse remote_list;
  ASSERT_TRUE(runs_->ListChannels(context().get(), list, &remote_list).ok());
  ASSERT_EQ(remote_list.channels_size(), local_list.channels_size());
  ASSERT_GT(local_list.channels_size(), 10);  // gauges, paddle, motions, tensions, loads
  for (int c = 0; c < local_list.channels_size(); ++c) {
    EXPECT_EQ(remote_list.channels(c).name(), local_list.channels(c).name());
    EXPECT_EQ(remote_list.channels(c).checksum(), local_list.channels(c).checksum())
        << local_list.channels(c).name();
    EXPECT_EQ(remote_list.channels(c).sample_count(), local_list.channels(c).sample_count());
  }

  const Series a = stream_all(*local_runs, local_id);
  const Series b = stream_all(*runs_, remote_id);
  ASSERT_EQ(b.order, a.order);
  for (const auto& name : a.order) {
    const auto& x = a.values.at(name);
    const auto& y = b.values.at(name);
    ASSERT_EQ(y.size(), x.size()) << name;
    EXPECT_EQ(x.size(), 2001u) << name;  // 10 s at 200 Hz
    EXPECT_EQ(std::bit_cast<std::uint64_t>(b.start_dt.at(name).first),
              std::bit_cast<std::uint64_t>(a.start_dt.at(name).first));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(b.start_dt.at(name).second),
              std::bit_cast<std::uint64_t>(a.start_dt.at(name).second));
    std::size_t differing = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (std::bit_cast<std::uint64_t>(x[i]) != std::bit_cast<std::uint64_t>(y[i])) ++differing;
    }
    EXPECT_EQ(differing, 0u) << name;
  }
  EXPECT_EQ(local.stop(), 0);
}

}  // namespace
