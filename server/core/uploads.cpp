#include "server/core/uploads.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "server/core/errors.hpp"
#include "server/core/listing.hpp"
#include "server/core/phases.hpp"
#include "server/core/spec.hpp"

namespace basintwin::server {

namespace {

using nlohmann::json;

// Version recorded for measured runs (they come from no engine).
constexpr const char* kMeasuredVersion = "measured";

}  // namespace

UploadResult Uploads::upload_measured_csv(UploadRequest request, std::string_view csv) {
  if (series_ == nullptr) throw internal_error("this server has no CSV reader");
  // The transport bounds the text (the HTTP body limit); upload_measured then applies the
  // sample limit to what it holds, as for gRPC uploads.
  try {
    request.channels = series_->read_csv(csv);
  } catch (const std::invalid_argument& e) {
    throw ServiceError(ErrorCode::kInvalidArgument, std::string("body = CSV: ") + e.what(), "body");
  }
  return upload_measured(request);
}

UploadResult Uploads::upload_measured(const UploadRequest& request) {
  if (request.case_name.empty()) {
    throw invalid_argument("case_name", "''", "a measured run needs a case label");
  }
  if (!(request.phase_deg >= 0.0 && request.phase_deg < 360.0)) {
    throw invalid_argument("phase_deg", format_number(request.phase_deg),
                           "must be in [0, 360) deg");
  }
  if (request.channels.empty()) {
    throw invalid_argument("channels", "none", "an upload needs at least one channel");
  }
  json metadata = parse_spec(request.metadata_json, "metadata_json");
  std::int64_t total = 0;
  std::set<std::string> names;
  for (std::size_t c = 0; c < request.channels.size(); ++c) {
    const Channel& channel = request.channels[c];
    const std::string field = "channels[" + std::to_string(c) + "]";
    if (channel.name.empty()) throw invalid_argument(field + ".name", "''", "must not be empty");
    if (!names.insert(channel.name).second) {
      throw invalid_argument(field + ".name", "'" + channel.name + "'", "appears twice");
    }
    if (!(channel.dt > 0.0) || !std::isfinite(channel.dt)) {
      throw invalid_argument(field + ".dt", format_number(channel.dt), "must be > 0 s");
    }
    if (!std::isfinite(channel.start_time)) {
      throw invalid_argument(field + ".start_time", format_number(channel.start_time),
                             "must be finite");
    }
    for (std::size_t i = 0; i < channel.values.size(); ++i) {
      if (!std::isfinite(channel.values[i])) {
        throw invalid_argument(field + ".values[" + std::to_string(i) + "]",
                               format_number(channel.values[i]), "samples must be finite");
      }
    }
    total += static_cast<std::int64_t>(channel.values.size());
  }
  if (total > max_upload_samples_) {
    throw too_large("upload of " + std::to_string(total) + " samples (" +
                    std::to_string(total * 8 / (1024 * 1024)) + " MiB) exceeds the limit of " +
                    std::to_string(max_upload_samples_) + " samples");
  }

  std::int64_t batch_id = 0;
  if (request.batch_id) {
    const BatchRecord batch = existing_batch(store_, *request.batch_id);
    const json made_by = json::parse(batch.request_json, nullptr, false);
    if (!(made_by.is_object() && made_by.value("measured", false))) {
      // A simulated batch's phases are all its own runs: a record cannot join it, and the
      // phase conflict that follows would not say why.
      throw invalid_argument("batch_id", std::to_string(batch.id),
                             "batch " + std::to_string(batch.id) +
                                 " holds simulated runs; a measured record joins only a batch "
                                 "of measured records (upload the first record without "
                                 "batch_id to start one, then its twins into that batch), and "
                                 "a measured pair is set beside a simulated one by comparing "
                                 "the two (CompareRuns per run, or the dashboard's pair "
                                 "comparison)");
    }
    if (request.group_index < 0 || request.group_index >= batch.group_count) {
      throw invalid_argument("group_index", std::to_string(request.group_index),
                             "batch " + std::to_string(batch.id) + " has groups 0 to " +
                                 std::to_string(batch.group_count - 1));
    }
    if (std::find(batch.phases_deg.begin(), batch.phases_deg.end(), request.phase_deg) ==
        batch.phases_deg.end()) {
      throw invalid_argument("phase_deg", format_number(request.phase_deg),
                             "batch " + std::to_string(batch.id) + " takes phases " +
                                 phase_list_text(batch.phases_deg));
    }
    batch_id = batch.id;
  } else {
    NewBatch batch;
    batch.kind = request.new_batch_kind;
    if (batch.kind == BatchKind::kSweep) {
      throw invalid_argument("new_batch_kind", "sweep", "allowed single, pair or four_phase");
    }
    batch.phases_deg = batch.kind == BatchKind::kSingle ? std::vector<double>{request.phase_deg}
                       : batch.kind == BatchKind::kPair ? kPairPhases
                                                        : kFourPhases;
    if (std::find(batch.phases_deg.begin(), batch.phases_deg.end(), request.phase_deg) ==
        batch.phases_deg.end()) {
      throw invalid_argument("phase_deg", format_number(request.phase_deg),
                             "a " + std::string(to_string(batch.kind)) + " batch takes phases " +
                                 phase_list_text(batch.phases_deg));
    }
    if (request.group_index != 0) {
      throw invalid_argument("group_index", std::to_string(request.group_index),
                             "a new batch has one group, 0");
    }
    batch.group_count = 1;
    batch.label = request.case_name + " measured";
    batch.request_json = json{{"kind", to_string(batch.kind)}, {"measured", true}}.dump();
    batch_id = store_.create_batch(batch, {})->id;
  }
  metadata["name"] = request.case_name;
  metadata["phase_deg"] = request.phase_deg;
  metadata["source"] = "MEASURED";
  NewRun run;
  run.group_index = request.group_index;
  run.case_name = request.case_name;
  run.phase_deg = request.phase_deg;
  run.source = RunSource::kMeasured;
  run.spec_json = canonical_json(metadata);
  run.spec_hash = sha256_hex(run.spec_json);
  run.engine_version = kMeasuredVersion;
  const auto run_id = store_.insert_measured_run(batch_id, run, request.channels);
  if (!run_id) {
    throw failed_precondition("batch " + std::to_string(batch_id) + " group " +
                              std::to_string(request.group_index) + " already has a run at phase " +
                              format_number(request.phase_deg));
  }
  RunRecord stored = existing_run(store_, *run_id);
  events_.run_changed(stored);
  return UploadResult{std::move(stored), existing_batch(store_, batch_id)};
}

}  // namespace basintwin::server
