// The CLI's connection to a BasinTwin server: the channel (plain, or TLS with --tls-ca),
// the bearer token on every call, deadlines from --timeout, and the calls the commands
// share. Every failed call throws CliError with the sentence from describe_status().
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "basintwin/v1/calibration.grpc.pb.h"
#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "client-cli/options.hpp"

namespace basintwin::cli {

// One channel's samples as downloaded: sample i is at start_time_s + i * dt_s.
struct Series {
  std::string name;
  double start_time_s = 0.0;
  double dt_s = 0.0;
  std::vector<double> values;
};

class Client {
 public:
  // Reads the CA file when TLS is asked for (CliError when it cannot). Connects lazily.
  explicit Client(const GlobalOptions& options);

  // A context with the token and, for kRequest, the --timeout deadline. Streams that last
  // as long as a run (watches, downloads) use kStream: no deadline.
  enum class Deadline { kRequest, kStream };
  std::unique_ptr<grpc::ClientContext> context(Deadline deadline = Deadline::kRequest) const;

  v1::Runs::Stub& runs() { return *runs_; }
  v1::CaseCatalog::Stub& catalog() { return *catalog_; }
  v1::Calibrations::Stub& calibrations() { return *calibrations_; }

  // Throws CliError when status is not OK; `what` names the call for the sentence
  // ("listing runs"). An OK status records that the server answered (see watch_run).
  void check(const grpc::Status& status, const std::string& what) const;

  const GlobalOptions& options() const { return options_; }

  // Shared calls.
  std::vector<v1::CaseSummary> list_cases();
  // The full spec JSON of a catalogue case (NOT_FOUND: kNotFound naming the case).
  std::string case_spec(const std::string& name);
  v1::Run get_run(std::int64_t run_id);
  v1::Batch get_batch(std::int64_t batch_id);
  // Every page of ListRuns.
  // Every run the filter (and its order) selects, page by page; with limit, the first
  // `limit` of them only (pages no larger than needed).
  std::vector<v1::Run> list_runs(const v1::ListRunsRequest& filter,
                                 std::optional<std::int64_t> limit = std::nullopt);
  std::vector<v1::ChannelInfo> list_channels(std::int64_t run_id);
  v1::Decomposition get_decomposition(std::int64_t batch_id, int group_index);
  // The whole stream of StreamSeries (run) or StreamDecomposition (parts), assembled per
  // channel in the order the server sent them; checks that chunks are contiguous.
  std::vector<Series> stream_series(std::int64_t run_id, const v1::SeriesSelection& selection);
  std::vector<Series> stream_decomposition(std::int64_t batch_id, int group_index,
                                           const v1::SeriesSelection& selection);
  // Follows WatchRun / WatchBatch, calling back with every update; returns the last one.
  // When the server goes away before the run or batch has ended, reconnects for up to
  // --reconnect seconds (telling the notice sink), then fails as any call does. A server
  // that answered an earlier call of this client (the submission before a --wait) counts as
  // heard, so one killed between the submission and the first update is waited for too.
  v1::Run watch_run(std::int64_t run_id, const std::function<void(const v1::Run&)>& update);
  v1::Batch watch_batch(std::int64_t batch_id, const std::function<void(const v1::Batch&)>& update);
  // Follows Calibrations.Watch the same way.
  v1::Calibration watch_calibration(std::int64_t id,
                                    const std::function<void(const v1::Calibration&)>& update);
  v1::Calibration get_calibration(std::int64_t id, bool details);

  // Where one-line messages about the connection go (the CLI: stderr). Unset: nowhere.
  void set_notice(std::function<void(const std::string&)> sink) { notice_ = std::move(sink); }

 private:
  template <typename Message, typename Open>
  Message follow(const Open& open, const std::function<void(const Message&)>& update,
                 const std::string& what);
  void notice(const std::string& line) const;

  GlobalOptions options_;
  std::function<void(const std::string&)> notice_;
  // When the server last answered a call of this client with OK (none yet: unset).
  mutable std::optional<std::chrono::steady_clock::time_point> last_answer_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Runs::Stub> runs_;
  std::unique_ptr<v1::CaseCatalog::Stub> catalog_;
  std::unique_ptr<v1::Calibrations::Stub> calibrations_;
};

// Adds one chunk to the series being assembled (exposed for the unit tests). Throws
// CliError(kError) when a chunk is out of order.
void append_chunk(std::vector<Series>& series, const v1::SeriesChunk& chunk);

}  // namespace basintwin::cli
