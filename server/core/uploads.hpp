// Uploads: a measured basin record stored as a SUCCEEDED run of source MEASURED, alone or
// joining a batch of measured records, so that measured pairs decompose like simulated ones.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/core_events.hpp"
#include "server/core/interfaces.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

struct UploadRequest {
  // Label of the measured case, e.g. "F11-basin-run-42".
  std::string case_name = {};
  // Phase shift psi of the measured run [deg], in [0, 360).
  double phase_deg = 0.0;
  // Join an existing batch (its group group_index must want this phase), or, when absent,
  // start a new batch of new_batch_kind (single, pair or four_phase) with this run in it.
  std::optional<std::int64_t> batch_id = {};
  int group_index = 0;
  BatchKind new_batch_kind = BatchKind::kSingle;
  // Anything else the client says about the record (units, basin, date) as a JSON object.
  std::string metadata_json = "{}";
  std::vector<Channel> channels = {};
};
struct UploadResult {
  RunRecord run;
  BatchRecord batch;
};

class Uploads {
 public:
  Uploads(Store& store, const SeriesAnalyzer* series, std::int64_t max_upload_samples,
          CoreEvents& events)
      : store_(store), series_(series), max_upload_samples_(max_upload_samples), events_(events) {}

  // Stores a measured record as a SUCCEEDED MEASURED run. INVALID_ARGUMENT naming the field
  // at fault; RESOURCE_EXHAUSTED (too large) past max_upload_samples.
  UploadResult upload_measured(const UploadRequest& request);
  // The same from a CSV record (request.channels is ignored): errors name the line and
  // column, field "body".
  UploadResult upload_measured_csv(UploadRequest request, std::string_view csv);

 private:
  Store& store_;
  const SeriesAnalyzer* series_;
  const std::int64_t max_upload_samples_;
  CoreEvents& events_;
};

}  // namespace basintwin::server
