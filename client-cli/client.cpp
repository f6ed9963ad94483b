#include "client-cli/client.hpp"

#include <grpc/support/log.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "client-cli/exit_codes.hpp"
#include "client-cli/output.hpp"
#include "client-cli/status.hpp"

namespace basintwin::cli {

namespace {

// Largest message the CLI accepts [bytes], as the server's default limit.
constexpr int kMaxMessageBytes = 16 * 1024 * 1024;

std::shared_ptr<grpc::ChannelCredentials> credentials(const GlobalOptions& options) {
  if (options.tls_ca.empty()) return grpc::InsecureChannelCredentials();
  std::ifstream in(options.tls_ca);
  if (!in) throw invalid_input("--tls-ca", options.tls_ca, "cannot read the file");
  std::stringstream pem;
  pem << in.rdbuf();
  if (pem.str().find("-----BEGIN CERTIFICATE-----") == std::string::npos) {
    throw invalid_input("--tls-ca", options.tls_ca, "must be a PEM file of CA certificates");
  }
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = pem.str();
  return grpc::SslCredentials(ssl);
}

// gRPC's own log lines ("E1213 ... Handshake failed ...") would reach the user beside the
// CLI's sentence; they are dropped unless GRPC_VERBOSITY asks for them (for debugging).
void quiet_grpc_log(gpr_log_func_args* /*args*/) {}

}  // namespace

Client::Client(const GlobalOptions& options) : options_(options) {
  if (std::getenv("GRPC_VERBOSITY") == nullptr) gpr_set_log_function(quiet_grpc_log);
  if (options_.server.empty() || options_.server.find(':') == std::string::npos) {
    throw invalid_input("--server", "\"" + options_.server + "\"",
                        "must be HOST:PORT, e.g. 127.0.0.1:50051");
  }
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(kMaxMessageBytes);
  arguments.SetMaxSendMessageSize(kMaxMessageBytes);
  // A watch reconnecting to a restarted server should find it within seconds; gRPC's own
  // reconnect backoff would otherwise grow to 120 s.
  arguments.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 4000);
  channel_ = grpc::CreateCustomChannel(options_.server, credentials(options_), arguments);
  runs_ = v1::Runs::NewStub(channel_);
  catalog_ = v1::CaseCatalog::NewStub(channel_);
  calibrations_ = v1::Calibrations::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> Client::context(Deadline deadline) const {
  auto context = std::make_unique<grpc::ClientContext>();
  if (deadline == Deadline::kRequest) {
    context->set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::microseconds(static_cast<std::int64_t>(options_.timeout_s * 1e6)));
  }
  if (!options_.token.empty()) context->AddMetadata("authorization", "Bearer " + options_.token);
  return context;
}

void Client::check(const grpc::Status& status, const std::string& what) const {
  if (status.ok()) {
    last_answer_ = std::chrono::steady_clock::now();
    return;
  }
  const StatusReport report = describe_status(status, options_.server, options_.timeout_s, what);
  throw CliError(report.code, report.message);
}

std::vector<v1::CaseSummary> Client::list_cases() {
  v1::ListCasesResponse response;
  check(catalog_->ListCases(context().get(), v1::ListCasesRequest{}, &response),
        "listing the case catalogue (basintwin.v1.CaseCatalog)");
  return {response.cases().begin(), response.cases().end()};
}

std::string Client::case_spec(const std::string& name) {
  v1::GetCaseRequest request;
  request.set_name(name);
  v1::GetCaseResponse response;
  const grpc::Status status = catalog_->GetCase(context().get(), request, &response);
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    throw CliError(ExitCode::kNotFound, "case " + name +
                                            " is not in the server's catalogue (`basintwin "
                                            "cases` lists it; --spec FILE submits your own).");
  }
  check(status, "reading case " + name + " (basintwin.v1.CaseCatalog)");
  return response.spec_json();
}

v1::Run Client::get_run(std::int64_t run_id) {
  v1::GetRunRequest request;
  request.set_run_id(run_id);
  v1::Run run;
  check(runs_->GetRun(context().get(), request, &run), "reading run " + std::to_string(run_id));
  return run;
}

v1::Batch Client::get_batch(std::int64_t batch_id) {
  v1::GetBatchRequest request;
  request.set_batch_id(batch_id);
  v1::Batch batch;
  check(runs_->GetBatch(context().get(), request, &batch),
        "reading batch " + std::to_string(batch_id));
  return batch;
}

std::vector<v1::Run> Client::list_runs(const v1::ListRunsRequest& filter,
                                       std::optional<std::int64_t> limit) {
  constexpr std::int64_t kLargestPage = 1000;
  std::vector<v1::Run> runs;
  v1::ListRunsRequest request = filter;
  while (true) {
    const std::int64_t wanted =
        limit ? std::min(kLargestPage, *limit - static_cast<std::int64_t>(runs.size()))
              : kLargestPage;
    if (wanted <= 0) break;
    request.set_page_size(static_cast<std::int32_t>(wanted));
    v1::ListRunsResponse response;
    check(runs_->ListRuns(context().get(), request, &response), "listing runs");
    runs.insert(runs.end(), response.runs().begin(), response.runs().end());
    if (response.next_page_token().empty()) break;
    request.set_page_token(response.next_page_token());
  }
  return runs;
}

std::vector<v1::ChannelInfo> Client::list_channels(std::int64_t run_id) {
  v1::ListChannelsRequest request;
  request.set_run_id(run_id);
  v1::ListChannelsResponse response;
  check(runs_->ListChannels(context().get(), request, &response),
        "listing the channels of run " + std::to_string(run_id));
  return {response.channels().begin(), response.channels().end()};
}

v1::Decomposition Client::get_decomposition(std::int64_t batch_id, int group_index) {
  v1::GetDecompositionRequest request;
  request.set_batch_id(batch_id);
  request.set_group_index(group_index);
  v1::Decomposition decomposition;
  check(runs_->GetDecomposition(context().get(), request, &decomposition),
        "reading the decomposition of batch " + std::to_string(batch_id));
  return decomposition;
}

void append_chunk(std::vector<Series>& series, const v1::SeriesChunk& chunk) {
  if (series.empty() || series.back().name != chunk.channel()) {
    if (chunk.first_index() != 0) {
      throw CliError(ExitCode::kError, "the server sent channel " + chunk.channel() +
                                           " starting at sample " +
                                           std::to_string(chunk.first_index()) + ", not 0.");
    }
    Series next{chunk.channel(), chunk.start_time_s(), chunk.dt_s(), {}};
    next.values.reserve(static_cast<std::size_t>(std::max<std::int64_t>(chunk.total_samples(), 0)));
    series.push_back(std::move(next));
  }
  Series& current = series.back();
  if (chunk.first_index() != static_cast<std::int64_t>(current.values.size())) {
    throw CliError(ExitCode::kError, "the server sent channel " + chunk.channel() +
                                         " out of order (sample " +
                                         std::to_string(chunk.first_index()) + " after " +
                                         std::to_string(current.values.size()) + ").");
  }
  current.values.insert(current.values.end(), chunk.values().begin(), chunk.values().end());
}

namespace {

template <typename Reader>
std::vector<Series> drain(Reader& reader, const Client& client, const std::string& what) {
  std::vector<Series> series;
  v1::SeriesChunk chunk;
  while (reader->Read(&chunk)) append_chunk(series, chunk);
  client.check(reader->Finish(), what);
  return series;
}

}  // namespace

std::vector<Series> Client::stream_series(std::int64_t run_id,
                                          const v1::SeriesSelection& selection) {
  v1::StreamSeriesRequest request;
  request.set_run_id(run_id);
  *request.mutable_selection() = selection;
  auto context = this->context(Deadline::kStream);
  auto reader = runs_->StreamSeries(context.get(), request);
  return drain(reader, *this, "downloading the series of run " + std::to_string(run_id));
}

std::vector<Series> Client::stream_decomposition(std::int64_t batch_id, int group_index,
                                                 const v1::SeriesSelection& selection) {
  v1::StreamDecompositionRequest request;
  request.set_batch_id(batch_id);
  request.set_group_index(group_index);
  *request.mutable_selection() = selection;
  auto context = this->context(Deadline::kStream);
  auto reader = runs_->StreamDecomposition(context.get(), request);
  return drain(reader, *this, "downloading the decomposition of batch " + std::to_string(batch_id));
}

namespace {

bool is_final(v1::RunState state) {
  return state == v1::RUN_STATE_SUCCEEDED || state == v1::RUN_STATE_FAILED ||
         state == v1::RUN_STATE_CANCELLED;
}

}  // namespace

// Follows one watch stream until its subject reaches a final state. A stream that ends
// before that (the server drained for a restart: OK with a non-final state; or was killed:
// UNAVAILABLE) is opened again, with a growing pause, for up to --reconnect seconds since
// the server was last heard; the new stream starts with the current state, so nothing is
// missed that matters (intermediate progress values may be skipped).
template <typename Message, typename Open>
Message Client::follow(const Open& open, const std::function<void(const Message&)>& update,
                       const std::string& what) {
  using Clock = std::chrono::steady_clock;
  Message last;
  bool have_last = false;
  // A server that answered an earlier call (the submission of a --wait) has been heard.
  const bool answered_before = last_answer_.has_value();
  auto heard = last_answer_.value_or(Clock::now());
  auto pause = std::chrono::milliseconds(250);
  bool announced = false;
  for (;;) {
    auto context = this->context(Deadline::kStream);
    auto reader = open(context.get());
    Message message;
    while (reader->Read(&message)) {
      if (announced) {
        notice("basintwin: reconnected to " + options_.server + "; " + what + " goes on.");
        announced = false;
      }
      update(message);
      last = message;
      have_last = true;
      heard = Clock::now();
      pause = std::chrono::milliseconds(250);
    }
    const grpc::Status status = reader->Finish();
    if (have_last && is_final(last.state())) return last;
    const bool went_away = status.ok() || status.error_code() == grpc::StatusCode::UNAVAILABLE;
    const auto budget = std::chrono::duration<double>(options_.reconnect_s);
    // A server never heard by this client is not "gone away": it fails at once, as any call.
    if (!went_away || !(have_last || answered_before) || Clock::now() - heard > budget) {
      check(status, what);
      return last;  // OK but not final, and no time left to wait: the caller reports it
    }
    if (!announced) {
      notice("basintwin: the server at " + options_.server + " went away while " + what +
             "; reconnecting for up to " + general(options_.reconnect_s) + " s (--reconnect).");
      announced = true;
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(4000));
  }
}

v1::Run Client::watch_run(std::int64_t run_id, const std::function<void(const v1::Run&)>& update) {
  v1::WatchRunRequest request;
  request.set_run_id(run_id);
  return follow<v1::Run>(
      [&](grpc::ClientContext* context) { return runs_->WatchRun(context, request); }, update,
      "watching run " + std::to_string(run_id));
}

v1::Batch Client::watch_batch(std::int64_t batch_id,
                              const std::function<void(const v1::Batch&)>& update) {
  v1::WatchBatchRequest request;
  request.set_batch_id(batch_id);
  return follow<v1::Batch>(
      [&](grpc::ClientContext* context) { return runs_->WatchBatch(context, request); }, update,
      "watching batch " + std::to_string(batch_id));
}

v1::Calibration Client::watch_calibration(
    std::int64_t id, const std::function<void(const v1::Calibration&)>& update) {
  v1::WatchCalibrationRequest request;
  request.set_id(id);
  return follow<v1::Calibration>(
      [&](grpc::ClientContext* context) { return calibrations_->Watch(context, request); }, update,
      "watching calibration " + std::to_string(id));
}

v1::Calibration Client::get_calibration(std::int64_t id, bool details) {
  v1::GetCalibrationRequest request;
  request.set_id(id);
  request.set_details(details);
  v1::Calibration response;
  check(calibrations_->Get(context().get(), request, &response),
        "reading calibration " + std::to_string(id));
  return response;
}

void Client::notice(const std::string& line) const {
  if (notice_) notice_(line);
}

}  // namespace basintwin::cli
