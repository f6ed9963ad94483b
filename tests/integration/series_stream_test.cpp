// The stored-run fetch through the real serve command (basintwin-server-testbed on
// loopback): a measured run of awkward samples (random finite bit patterns, subnormals,
// -0.0, the largest and smallest doubles) uploaded over gRPC, streamed back with
// StreamSeries (the default chunks, small chunks, a channel selection in the asked order, a
// window with decimation), each sample compared bit for bit with the uploaded one and with
// the one the store holds (read from the file after the server stopped); the chunks'
// fields (first_index, total_samples, last, start and dt); and the server's wire bytes,
// received raw through a generic call, equal to what protobuf's own serialisation of the
// parsed message gives (so any client library reads them as it reads any SeriesChunk).
// The decomposition stream takes the same path: its parts are the half-difference and
// half-sum of the two uploaded records, exactly. Source of the expectations: the uploaded
// values themselves (tolerance: none, bit equality).
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "basintwin/v1/runs.grpc.pb.h"
#include "server/storage/store.hpp"
#include "tests/testing/grpc_upload.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;

void set_deadline(grpc::ClientContext& context) {
  context.set_deadline(std::chrono::system_clock::now() + 60s);
}

std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }

// Finite doubles of random bits (a non-finite pattern is drawn again), with the edge values
// first.
std::vector<double> awkward_samples(std::size_t count, std::mt19937_64& random) {
  std::vector<double> values{-0.0,
                             0.0,
                             std::numeric_limits<double>::denorm_min(),
                             -std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::lowest(),
                             std::bit_cast<double>(std::uint64_t{0x000fffffffffffff})};
  values.resize(std::min(values.size(), count));
  while (values.size() < count) {
    const double value = std::bit_cast<double>(random());
    if (std::isfinite(value)) values.push_back(value);
  }
  return values;
}

using Record = testing::UploadChannel;

struct Streamed {
  std::vector<v1::SeriesChunk> chunks;
  std::map<std::string, std::vector<double>> channels;
  std::vector<std::string> order;  // channel names in the order they arrived
};

Streamed stream(v1::Runs::Stub& stub, std::int64_t run_id, const v1::SeriesSelection& selection) {
  grpc::ClientContext context;
  set_deadline(context);
  v1::StreamSeriesRequest request;
  request.set_run_id(run_id);
  *request.mutable_selection() = selection;
  auto reader = stub.StreamSeries(&context, request);
  Streamed out;
  v1::SeriesChunk chunk;
  while (reader->Read(&chunk)) {
    auto& values = out.channels[chunk.channel()];
    if (values.empty()) out.order.push_back(chunk.channel());
    EXPECT_EQ(static_cast<std::int64_t>(values.size()), chunk.first_index()) << chunk.channel();
    values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    out.chunks.push_back(chunk);
  }
  const grpc::Status status = reader->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  return out;
}

void expect_bits(const std::vector<double>& got, const std::vector<double>& want,
                 const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(bits(got[i]), bits(want[i])) << what << " sample " << i;
  }
}

// StreamSeries as raw messages through a generic call: each message's bytes as sent.
std::vector<std::string> raw_stream(const std::shared_ptr<grpc::Channel>& channel,
                                    std::int64_t run_id) {
  grpc::GenericStub generic(channel);
  grpc::CompletionQueue queue;
  grpc::ClientContext context;
  set_deadline(context);
  auto call = generic.PrepareCall(&context, "/basintwin.v1.Runs/StreamSeries", &queue);
  const auto await = [&](std::intptr_t want) {
    void* tag = nullptr;
    bool ok = false;
    EXPECT_TRUE(queue.Next(&tag, &ok));
    EXPECT_EQ(reinterpret_cast<std::intptr_t>(tag), want);
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  EXPECT_TRUE(await(1));
  v1::StreamSeriesRequest request;
  request.set_run_id(run_id);
  const std::string text = request.SerializeAsString();
  grpc::Slice slice(text);
  grpc::ByteBuffer buffer(&slice, 1);
  call->WriteLast(buffer, grpc::WriteOptions(), reinterpret_cast<void*>(2));
  EXPECT_TRUE(await(2));
  std::vector<std::string> messages;
  while (true) {
    grpc::ByteBuffer message;
    call->Read(&message, reinterpret_cast<void*>(3));
    if (!await(3)) break;
    std::vector<grpc::Slice> slices;
    EXPECT_TRUE(message.Dump(&slices).ok());
    std::string bytes;
    for (const auto& part : slices) {
      bytes.append(reinterpret_cast<const char*>(part.begin()), part.size());
    }
    messages.push_back(std::move(bytes));
  }
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(4));
  EXPECT_TRUE(await(4));
  EXPECT_TRUE(status.ok()) << status.error_message();
  queue.Shutdown();
  void* tag = nullptr;
  bool ok = false;
  while (queue.Next(&tag, &ok)) {
  }
  return messages;
}

v1::UploadResponse upload(v1::Runs::Stub& stub, const std::vector<Record>& records, double phase,
                          std::int64_t batch_id, v1::BatchKind kind) {
  grpc::ClientContext context;
  set_deadline(context);
  v1::UploadMetadata metadata;
  metadata.set_case_name("awkward");
  metadata.set_phase_deg(phase);
  metadata.set_batch_id(batch_id);
  metadata.set_new_batch_kind(kind);
  v1::UploadResponse response;
  const grpc::Status status =
      testing::upload_measured_run(stub, context, std::move(metadata), records, response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response;
}

class SeriesStreamTest : public testing::TempDirTest {};

TEST_F(SeriesStreamTest, StreamedSamplesAreTheStoredOnesBitForBit) {
  std::mt19937_64 random(2026);
  // 70,001 samples span two default chunks of 65,536; 12,001 is the 60 s, 200 Hz record.
  const std::vector<Record> records{{"long", -1.5, 0.005, awkward_samples(70001, random)},
                                    {"eta.WG1", 0.0, 0.005, awkward_samples(12001, random)},
                                    {"one", 2.0, 0.25, awkward_samples(1, random)}};
  const auto data_dir = temp_path() / "data";
  testing::ServerProcess server(testing::project_binary("basintwin-server-testbed"),
                                {"serve", "--data-dir", data_dir.string(), "--grpc-listen",
                                 "127.0.0.1:{port}", "--workers", "1"},
                                temp_path() / "server.log");
  const auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto stub = v1::Runs::NewStub(channel);
  const v1::UploadResponse uploaded = upload(*stub, records, 0.0, 0, v1::BATCH_KIND_SINGLE);
  const std::int64_t run_id = uploaded.run().id();
  ASSERT_GT(run_id, 0) << server.log();

  // Every channel, default chunks: stored order, 65,536 samples a chunk.
  const Streamed all = stream(*stub, run_id, {});
  ASSERT_EQ(all.order, (std::vector<std::string>{"long", "eta.WG1", "one"}));
  ASSERT_EQ(all.chunks.size(), 4u);
  EXPECT_EQ(all.chunks[0].values_size(), 65536);
  EXPECT_FALSE(all.chunks[0].last());
  EXPECT_EQ(all.chunks[1].first_index(), 65536);
  EXPECT_TRUE(all.chunks[1].last());
  for (const auto& chunk : all.chunks) {
    const auto& record = *std::find_if(records.begin(), records.end(),
                                       [&](const Record& r) { return r.name == chunk.channel(); });
    EXPECT_EQ(chunk.total_samples(), static_cast<std::int64_t>(record.values.size()));
    EXPECT_EQ(bits(chunk.start_time_s()), bits(record.start));
    EXPECT_EQ(bits(chunk.dt_s()), bits(record.dt));
  }
  for (const Record& record : records)
    expect_bits(all.channels.at(record.name), record.values, record.name + " (default chunks)");

  // Small chunks and a selection: the asked order, 1000 samples a chunk.
  v1::SeriesSelection selection;
  selection.add_channels("one");
  selection.add_channels("long");
  selection.set_chunk_samples(1000);
  const Streamed some = stream(*stub, run_id, selection);
  ASSERT_EQ(some.order, (std::vector<std::string>{"one", "long"}));
  EXPECT_EQ(some.chunks.size(), 1u + 71u);
  expect_bits(some.channels.at("long"), records[0].values, "long (chunks of 1000)");
  expect_bits(some.channels.at("one"), records[2].values, "one (chunks of 1000)");

  // A window with decimation: samples at t in [10, 20] s every third one.
  v1::SeriesSelection window;
  window.add_channels("eta.WG1");
  window.set_start_time_s(10.0);
  window.set_end_time_s(20.0);
  window.set_decimation(3);
  const Streamed windowed = stream(*stub, run_id, window);
  std::vector<double> expected;
  for (std::size_t i = 2000; i <= 4000; i += 3) expected.push_back(records[1].values[i]);
  expect_bits(windowed.channels.at("eta.WG1"), expected, "eta.WG1 window");
  ASSERT_EQ(windowed.chunks.size(), 1u);
  EXPECT_DOUBLE_EQ(windowed.chunks[0].start_time_s(), 10.0);
  EXPECT_DOUBLE_EQ(windowed.chunks[0].dt_s(), 0.015);

  // The wire bytes are protobuf's own serialisation of what they parse to.
  const std::vector<std::string> raw = raw_stream(channel, run_id);
  ASSERT_EQ(raw.size(), all.chunks.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    v1::SeriesChunk parsed;
    ASSERT_TRUE(parsed.ParseFromString(raw[i])) << i;
    EXPECT_EQ(parsed.SerializeAsString(), raw[i]) << "message " << i;
    EXPECT_EQ(parsed.SerializeAsString(), all.chunks[i].SerializeAsString()) << "message " << i;
  }

  // A pair's decomposition (the test bed's half difference and half sum) streams the same
  // way; its parts are exact functions of the two records (both scaled by 1/4 so that no
  // sum overflows).
  const auto quarter = [&](std::vector<Record> scaled, bool redraw) {
    for (auto& record : scaled) {
      if (redraw) record.values = awkward_samples(record.values.size(), random);
      for (double& value : record.values) value = std::ldexp(value, -2);
    }
    return scaled;
  };
  const std::vector<Record> crest = quarter(records, false);
  const std::vector<Record> trough = quarter(records, true);
  const v1::UploadResponse pair = upload(*stub, crest, 0.0, 0, v1::BATCH_KIND_PAIR);
  upload(*stub, trough, 180.0, pair.batch().id(), v1::BATCH_KIND_PAIR);
  v1::Decomposition decomposition;
  for (int attempt = 0; attempt < 600; ++attempt) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetDecompositionRequest get;
    get.set_batch_id(pair.batch().id());
    if (stub->GetDecomposition(&context, get, &decomposition).ok()) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(decomposition.state(), v1::DECOMPOSITION_STATE_SUCCEEDED) << server.log();
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::StreamDecompositionRequest request;
    request.set_batch_id(pair.batch().id());
    request.mutable_selection()->add_channels("long.odd");
    request.mutable_selection()->add_channels("one.even");
    auto reader = stub->StreamDecomposition(&context, request);
    std::map<std::string, std::vector<double>> parts;
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk)) {
      auto& values = parts[chunk.channel()];
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    }
    ASSERT_TRUE(reader->Finish().ok());
    std::vector<double> odd;
    for (std::size_t i = 0; i < records[0].values.size(); ++i) {
      odd.push_back(0.5 * (crest[0].values[i] - trough[0].values[i]));
    }
    expect_bits(parts.at("long.odd"), odd, "long.odd");
    expect_bits(parts.at("one.even"), {0.5 * (crest[2].values[0] + trough[2].values[0])},
                "one.even");
  }

  // What the store holds is what was streamed.
  ASSERT_EQ(server.stop(), 0) << server.log();
  server::Store store(data_dir);
  for (const Record& record : records) {
    const auto stored = store.read_channel({server::ChannelOwnerKind::kRun, run_id}, record.name);
    ASSERT_TRUE(stored.has_value()) << record.name;
    expect_bits(stored->values, all.channels.at(record.name), record.name + " (stored)");
  }
}

}  // namespace
}  // namespace basintwin
