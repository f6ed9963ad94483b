// The gRPC transport's shared reactors (server/grpc/reactors.hpp) through RunsService on an
// in-process channel (no socket), over a real ServiceCore on a temporary store with the
// core's test doubles: a watch streams snapshots until the final state and ends OK, refuses an
// unknown id and a missing token; an upload stream is read message by message, refused at the
// first bad message naming the field (also in the google.rpc.BadRequest details), refused
// when it never sent its metadata or passes the size limit, and stored on the request pool
// otherwise; a series stream ends at a corrupt channel after the verified ones, and a client
// may leave it midway. The statuses and messages are those docs/server.md documents.
#include "server/grpc/runs_service.hpp"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "basintwin/v1/runs.grpc.pb.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/core/test_doubles.hpp"
#include "server/executor/executor.hpp"
#include "server/storage/sqlite.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using namespace std::chrono_literals;
constexpr const char* kToken = "0123456789abcdef-secret";

std::string sine_spec(double amplitude) {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":0.5,"dt":0.01})";
}

// The field of a status's google.rpc.BadRequest, "" without one.
std::string field_of(const grpc::Status& status) {
  google::rpc::Status details;
  if (!details.ParseFromString(status.error_details())) return "";
  for (const auto& any : details.details()) {
    google::rpc::BadRequest bad;
    if (any.UnpackTo(&bad) && bad.field_violations_size() > 0) {
      return bad.field_violations(0).field();
    }
  }
  return "";
}

class RunsServiceTest : public basintwin::testing::TempDirTest {
 protected:
  void start(std::optional<std::string> token = std::nullopt) {
    ServiceOptions options;
    options.max_upload_samples = 1000;
    core_ = std::make_unique<ServiceCore>(temp_path() / "data", engine_, analyzer_,
                                          local_executor_factory(), options);
    core_->start();
    service_ = std::make_unique<RunsService>(*core_, RunsServiceOptions{2, std::move(token)});
    grpc::ServerBuilder builder;
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::Runs::NewStub(server_->InProcessChannel({}));
  }
  void TearDown() override {
    if (server_) server_->Shutdown(std::chrono::system_clock::now() + 2s);
    if (service_) service_->stop();
  }
  std::unique_ptr<grpc::ClientContext> context(const std::string& authorization = "") {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + 30s);
    if (!authorization.empty()) c->AddMetadata("authorization", authorization);
    return c;
  }
  v1::SubmitResponse submit(double amplitude) {
    v1::SubmitRunRequest request;
    request.set_spec_json(sine_spec(amplitude));
    v1::SubmitResponse response;
    const grpc::Status status = stub_->SubmitRun(context().get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  }
  // An upload of the given messages; the call's status, the response in *out.
  grpc::Status upload(const std::vector<v1::UploadChunk>& chunks, v1::UploadResponse* out) {
    auto c = context();
    auto writer = stub_->UploadMeasuredRun(c.get(), out);
    for (const auto& chunk : chunks) {
      if (!writer->Write(chunk)) break;  // the server finished the call early (a refusal)
    }
    writer->WritesDone();
    return writer->Finish();
  }
  static v1::UploadChunk metadata(int channels = 1) {
    v1::UploadChunk chunk;
    auto* m = chunk.mutable_metadata();
    m->set_case_name("basin-1");
    m->set_phase_deg(0.0);
    for (int c = 0; c < channels; ++c) {
      auto* info = m->add_channels();
      info->set_name(c == 0 ? "eta.WG1" : "surge");
      info->set_start_time_s(0.0);
      info->set_dt_s(0.01);
    }
    return chunk;
  }
  static v1::UploadChunk data(const std::string& channel, int samples) {
    v1::UploadChunk chunk;
    chunk.mutable_data()->set_channel(channel);
    for (int i = 0; i < samples; ++i) chunk.mutable_data()->add_values(0.001 * i);
    return chunk;
  }

  testing::SineEngine engine_;
  testing::HalfSumAnalyzer analyzer_;
  std::unique_ptr<ServiceCore> core_;
  std::unique_ptr<RunsService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::Runs::Stub> stub_;
};

TEST_F(RunsServiceTest, AWatchStreamsSnapshotsToTheFinalStateAndEnds) {
  start();
  const v1::SubmitResponse submitted = submit(0.2);
  v1::WatchRunRequest request;
  request.set_run_id(submitted.runs(0).id());
  auto c = context();
  auto reader = stub_->WatchRun(c.get(), request);
  std::vector<v1::Run> seen;
  v1::Run run;
  while (reader->Read(&run)) seen.push_back(run);
  const grpc::Status status = reader->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back().state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(seen.back().id(), submitted.runs(0).id());
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GE(seen[i].state(), seen[i - 1].state()) << "states move forward only";
  }
  // A batch's watch too: to its final state, then the end.
  v1::WatchBatchRequest batch_request;
  batch_request.set_batch_id(submitted.batch().id());
  auto bc = context();
  auto batch_reader = stub_->WatchBatch(bc.get(), batch_request);
  std::vector<v1::Batch> batches;
  v1::Batch batch;
  while (batch_reader->Read(&batch)) batches.push_back(batch);
  EXPECT_TRUE(batch_reader->Finish().ok());
  ASSERT_FALSE(batches.empty());
  EXPECT_EQ(batches.back().state(), v1::RUN_STATE_SUCCEEDED);

  request.set_run_id(4242);
  auto uc = context();
  auto unknown = stub_->WatchRun(uc.get(), request);
  EXPECT_FALSE(unknown->Read(&run));
  const grpc::Status not_found = unknown->Finish();
  EXPECT_EQ(not_found.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(not_found.error_message().find("4242"), std::string::npos);
}

TEST_F(RunsServiceTest, WithATokenWatchesUploadsAndUnaryCallsNeedIt) {
  start(kToken);
  v1::WatchRunRequest request;
  request.set_run_id(1);
  for (const std::string header : {"", "Bearer wrong"}) {
    auto c = context(header);
    auto reader = stub_->WatchRun(c.get(), request);
    v1::Run run;
    EXPECT_FALSE(reader->Read(&run));
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED) << header;
    v1::GetRunRequest get;
    get.set_run_id(1);
    EXPECT_EQ(stub_->GetRun(context(header).get(), get, &run).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  v1::UploadResponse response;
  EXPECT_EQ(upload({metadata(), data("eta.WG1", 10)}, &response).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  // With the token the watch reaches the core (which knows no run 1).
  auto c = context(std::string("Bearer ") + kToken);
  auto reader = stub_->WatchRun(c.get(), request);
  v1::Run run;
  EXPECT_FALSE(reader->Read(&run));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(RunsServiceTest, AnUploadIsReadMessageByMessageThenStoredOrRefusedNamingTheField) {
  start();
  v1::UploadResponse response;
  const grpc::Status stored = upload(
      {metadata(2), data("eta.WG1", 50), data("surge", 50), data("eta.WG1", 50), data("surge", 50)},
      &response);
  ASSERT_TRUE(stored.ok()) << stored.error_message();
  EXPECT_EQ(response.run().source(), v1::RUN_SOURCE_MEASURED);
  EXPECT_EQ(response.run().state(), v1::RUN_STATE_SUCCEEDED);
  v1::ListChannelsRequest list;
  list.set_run_id(response.run().id());
  v1::ListChannelsResponse channels;
  ASSERT_TRUE(stub_->ListChannels(context().get(), list, &channels).ok());
  ASSERT_EQ(channels.channels_size(), 2);
  EXPECT_EQ(channels.channels(0).sample_count(), 100);  // both chunks of each channel

  const auto refused = [&](const std::vector<v1::UploadChunk>& chunks, grpc::StatusCode code,
                           const std::string& field, const std::string& fragment) {
    v1::UploadResponse ignored;
    const grpc::Status status = upload(chunks, &ignored);
    EXPECT_EQ(status.error_code(), code) << status.error_message();
    EXPECT_EQ(field_of(status), field) << status.error_message();
    EXPECT_NE(status.error_message().find(fragment), std::string::npos) << status.error_message();
  };
  refused({data("eta.WG1", 5)}, grpc::StatusCode::INVALID_ARGUMENT, "data",
          "send UploadMetadata first");
  refused({}, grpc::StatusCode::INVALID_ARGUMENT, "metadata",
          "an upload starts with UploadMetadata");
  refused({metadata(), metadata()}, grpc::StatusCode::INVALID_ARGUMENT, "metadata",
          "send UploadMetadata once");
  refused({metadata(), data("heave", 5)}, grpc::StatusCode::INVALID_ARGUMENT, "data.channel",
          "not declared in the metadata");
  refused({metadata(), v1::UploadChunk()}, grpc::StatusCode::INVALID_ARGUMENT, "part",
          "carries metadata or data");
  // Past the server's max_upload_samples (1000 here) as the samples arrive.
  refused({metadata(), data("eta.WG1", 600), data("eta.WG1", 600)},
          grpc::StatusCode::RESOURCE_EXHAUSTED, "", "max_upload_samples");
}

// The series stream writes each channel as soon as it is verified: a channel that fails its
// hash after others were sent ends the stream with INTERNAL naming it, after the messages of
// the channels before it (verified, so correct); request errors come before any message; a
// client that cancels after the first message ends the call without harm to the next one.
TEST_F(RunsServiceTest, TheSeriesStreamEndsAtACorruptChannelAfterTheVerifiedOnes) {
  start();
  UploadRequest request;
  request.case_name = "basin-1";
  for (const char* name : {"a", "b", "c"}) {
    Channel channel{name, 0.0, 0.01, {}};
    for (int i = 0; i < 300; ++i) channel.values.push_back(0.001 * i + (name[0] - 'a'));
    request.channels.push_back(std::move(channel));
  }
  const std::int64_t run_id = core_->upload_measured(request).run.id;
  const auto stream = [&](const std::vector<std::string>& names, int chunk_samples,
                          std::vector<v1::SeriesChunk>* chunks) {
    auto c = context();
    v1::StreamSeriesRequest series;
    series.set_run_id(run_id);
    for (const auto& name : names) series.mutable_selection()->add_channels(name);
    series.mutable_selection()->set_chunk_samples(chunk_samples);
    auto reader = stub_->StreamSeries(c.get(), series);
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk)) chunks->push_back(chunk);
    return reader->Finish();
  };
  std::vector<v1::SeriesChunk> whole;
  ASSERT_TRUE(stream({}, 100, &whole).ok());
  ASSERT_EQ(whole.size(), 9u);  // 3 channels of 3 chunks

  // Request errors come before any message.
  std::vector<v1::SeriesChunk> none;
  const grpc::Status unknown = stream({"a", "surge"}, 0, &none);
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::NOT_FOUND) << unknown.error_message();
  EXPECT_NE(unknown.error_message().find("it has a, b, c"), std::string::npos)
      << unknown.error_message();
  const grpc::Status big = stream({}, 65537, &none);
  EXPECT_EQ(big.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << big.error_message();
  EXPECT_TRUE(none.empty());

  // A client leaving after the first message: the server ends the call, the next is served.
  {
    auto c = context();
    v1::StreamSeriesRequest series;
    series.set_run_id(run_id);
    series.mutable_selection()->set_chunk_samples(1);
    auto reader = stub_->StreamSeries(c.get(), series);
    v1::SeriesChunk chunk;
    ASSERT_TRUE(reader->Read(&chunk));
    c->TryCancel();
    while (reader->Read(&chunk)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }

  // Channel b's stored bytes altered: a's messages arrive (as stored), then the error.
  {
    sqlite::Connection raw(temp_path() / "data" / kDatabaseFileName);
    raw.exec(
        "UPDATE channel_chunks SET data = zeroblob(length(data)) WHERE channel_id = "
        "(SELECT id FROM channels WHERE name = 'b')");
  }
  std::vector<v1::SeriesChunk> partial;
  const grpc::Status corrupt = stream({}, 100, &partial);
  EXPECT_EQ(corrupt.error_code(), grpc::StatusCode::INTERNAL) << corrupt.error_message();
  EXPECT_NE(corrupt.error_message().find("'b'"), std::string::npos) << corrupt.error_message();
  ASSERT_EQ(partial.size(), 3u);
  for (std::size_t i = 0; i < partial.size(); ++i) {
    EXPECT_EQ(partial[i].SerializeAsString(), whole[i].SerializeAsString()) << i;
  }
}

}  // namespace
}  // namespace basintwin::server
