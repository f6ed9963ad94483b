// Uploading a measured record over gRPC (basintwin.v1.Runs.UploadMeasuredRun) as a client
// does: one metadata message listing the channels, then each channel's samples in chunks. For
// the tests and benches that drive a real server.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <string>
#include <vector>

#include "basintwin/v1/runs.grpc.pb.h"

namespace basintwin::testing {

// One channel of the record: its name, the time of its first sample [s], its step [s] and its
// samples.
struct UploadChannel {
  std::string name;
  double start = 0.0;
  double dt = 0.0;
  std::vector<double> values;
};

// A synthetic pair member for load and fetch benches: `channel_count` channels of `samples`
// samples at 200 Hz from t = 0 (channel 0 "eta.WG1", then "ch1", "ch2" ...), each l + 0.3 l^2
// with l = s 0.05 exp(-t'^2 / 20) cos(3.1 t' + 0.1 c), t' = t - 30 s, and s = 1 at phase 0,
// -1 otherwise: crest and trough have a linear (odd) and a quadratic (even) part.
std::vector<UploadChannel> synthetic_pair_member(double phase_deg, int channel_count,
                                                 std::size_t samples);

// Streams one upload on `context`: `metadata` (case, phase, batch and units as the caller set
// them) with the channels' names, start times and steps added, then every channel's samples
// in chunks of at most `chunk_samples`. Returns the call's status; `response` holds the stored
// record when it is OK.
grpc::Status upload_measured_run(basintwin::v1::Runs::Stub& stub, grpc::ClientContext& context,
                                 basintwin::v1::UploadMetadata metadata,
                                 const std::vector<UploadChannel>& channels,
                                 basintwin::v1::UploadResponse& response,
                                 std::size_t chunk_samples = 8192);

}  // namespace basintwin::testing
