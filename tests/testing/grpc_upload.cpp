#include "tests/testing/grpc_upload.hpp"

#include <algorithm>
#include <cmath>

namespace basintwin::testing {

std::vector<UploadChannel> synthetic_pair_member(double phase_deg, int channel_count,
                                                 std::size_t samples) {
  const double sign = phase_deg == 0 ? 1.0 : -1.0;
  std::vector<UploadChannel> channels;
  for (int c = 0; c < channel_count; ++c) {
    UploadChannel channel{c == 0 ? std::string("eta.WG1") : "ch" + std::to_string(c), 0.0, 0.005,
                          std::vector<double>(samples)};
    for (std::size_t i = 0; i < samples; ++i) {
      const double t = 0.005 * static_cast<double>(i) - 30.0;
      const double l = sign * 0.05 * std::exp(-t * t / 20.0) * std::cos(3.1 * t + 0.1 * c);
      channel.values[i] = l + 0.3 * l * l;
    }
    channels.push_back(std::move(channel));
  }
  return channels;
}

grpc::Status upload_measured_run(basintwin::v1::Runs::Stub& stub, grpc::ClientContext& context,
                                 basintwin::v1::UploadMetadata metadata,
                                 const std::vector<UploadChannel>& channels,
                                 basintwin::v1::UploadResponse& response,
                                 std::size_t chunk_samples) {
  for (const UploadChannel& channel : channels) {
    auto* info = metadata.add_channels();
    info->set_name(channel.name);
    info->set_start_time_s(channel.start);
    info->set_dt_s(channel.dt);
  }
  auto writer = stub.UploadMeasuredRun(&context, &response);
  basintwin::v1::UploadChunk head;
  *head.mutable_metadata() = std::move(metadata);
  // A write fails only when the call has ended; Finish then says why.
  bool open = writer->Write(head);
  for (const UploadChannel& channel : channels) {
    for (std::size_t first = 0; open && first < channel.values.size(); first += chunk_samples) {
      basintwin::v1::UploadChunk data;
      data.mutable_data()->set_channel(channel.name);
      const std::size_t end = std::min(channel.values.size(), first + chunk_samples);
      data.mutable_data()->mutable_values()->Add(channel.values.begin() + first,
                                                 channel.values.begin() + end);
      open = writer->Write(data);
    }
  }
  if (open) writer->WritesDone();
  return writer->Finish();
}

}  // namespace basintwin::testing
