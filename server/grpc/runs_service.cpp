#include "server/grpc/runs_service.hpp"

#include <boost/asio/post.hpp>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>

#include "server/api/convert.hpp"
#include "server/grpc/auth.hpp"
#include "server/grpc/reactors.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

namespace {

// Samples per streamed chunk by default: 8192 float64 = 64 KiB, far below the message size
// limit, big enough that a 12000-sample channel takes two messages.
constexpr int kDefaultChunkSamples = 8192;
constexpr int kMaxChunkSamples = 65536;

ChannelWindow window_of(const v1::SeriesSelection& selection) {
  ChannelWindow window;
  if (selection.start_time_s() != 0.0) window.start_time = selection.start_time_s();
  if (selection.end_time_s() != 0.0) window.end_time = selection.end_time_s();
  window.decimation = selection.decimation() == 0 ? 1 : selection.decimation();
  return window;
}

int chunk_samples_of(const v1::SeriesSelection& selection) {
  const int requested = selection.chunk_samples();
  if (requested == 0) return kDefaultChunkSamples;
  if (requested < 0 || requested > kMaxChunkSamples) {
    throw invalid_argument("selection.chunk_samples", std::to_string(requested),
                           "must be in [1, " + std::to_string(kMaxChunkSamples) +
                               "], or 0 for the default of " +
                               std::to_string(kDefaultChunkSamples));
  }
  return requested;
}

void append_chunks(const Channel& channel, int chunk_samples,
                   std::vector<v1::SeriesChunk>& chunks) {
  const auto total = static_cast<std::int64_t>(channel.values.size());
  std::int64_t first = 0;
  do {
    const std::int64_t end = std::min<std::int64_t>(total, first + chunk_samples);
    v1::SeriesChunk& chunk = chunks.emplace_back();
    chunk.set_channel(channel.name);
    chunk.set_start_time_s(channel.start_time);
    chunk.set_dt_s(channel.dt);
    chunk.set_first_index(first);
    chunk.set_total_samples(total);
    chunk.mutable_values()->Add(channel.values.begin() + first, channel.values.begin() + end);
    chunk.set_last(end == total);
    first = end;
  } while (first < total);
}

// Writes prepared chunks one after the other, then finishes.
class ChunkWriter final : public grpc::ServerWriteReactor<v1::SeriesChunk> {
 public:
  void start(std::vector<v1::SeriesChunk> chunks) {
    chunks_ = std::move(chunks);
    write_next();
  }
  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "the client stopped reading"));
      return;
    }
    write_next();
  }
  void OnDone() override { delete this; }

 private:
  void write_next() {
    if (next_ == chunks_.size()) {
      Finish(grpc::Status::OK);
      return;
    }
    StartWrite(&chunks_[next_++]);
  }
  std::vector<v1::SeriesChunk> chunks_;
  std::size_t next_ = 0;
};

// UploadMetadata then UploadData chunks (a PooledReader's sink), the size limit enforced as
// they arrive; the record is stored on the request pool once the client is done.
class UploadSink {
 public:
  UploadSink(ServiceCore& core, v1::UploadResponse* response) : core_(&core), response_(response) {}

  void absorb(const v1::UploadChunk& chunk) {
    if (chunk.has_metadata()) {
      if (have_metadata_) {
        throw invalid_argument("metadata", "a second metadata message",
                               "send UploadMetadata once, as the first message");
      }
      have_metadata_ = true;
      const v1::UploadMetadata& metadata = chunk.metadata();
      request_.case_name = metadata.case_name();
      request_.phase_deg = metadata.phase_deg();
      if (metadata.batch_id() > 0) request_.batch_id = metadata.batch_id();
      request_.group_index = metadata.group_index();
      switch (metadata.new_batch_kind()) {
        case v1::BATCH_KIND_PAIR:
          request_.new_batch_kind = BatchKind::kPair;
          break;
        case v1::BATCH_KIND_FOUR_PHASE:
          request_.new_batch_kind = BatchKind::kFourPhase;
          break;
        case v1::BATCH_KIND_SWEEP:
          request_.new_batch_kind = BatchKind::kSweep;  // refused by the core, naming it
          break;
        default:
          request_.new_batch_kind = BatchKind::kSingle;
      }
      request_.metadata_json = metadata.metadata_json().empty() ? "{}" : metadata.metadata_json();
      if (!metadata.units().empty()) {
        auto parsed = nlohmann::json::parse(request_.metadata_json, nullptr, false);
        if (parsed.is_object()) {
          for (const auto& [channel, unit] : metadata.units()) parsed["units"][channel] = unit;
          request_.metadata_json = parsed.dump();
        }
      }
      for (const auto& info : metadata.channels()) {
        if (index_.count(info.name()) > 0) {
          throw invalid_argument("metadata.channels.name", "'" + info.name() + "'",
                                 "each channel is declared once");
        }
        index_[info.name()] = request_.channels.size();
        request_.channels.push_back({info.name(), info.start_time_s(), info.dt_s(), {}});
      }
      return;
    }
    if (chunk.has_data()) {
      if (!have_metadata_) {
        throw invalid_argument("data", "before metadata", "send UploadMetadata first");
      }
      const auto it = index_.find(chunk.data().channel());
      if (it == index_.end()) {
        throw invalid_argument("data.channel", "'" + chunk.data().channel() + "'",
                               "not declared in the metadata");
      }
      samples_ += chunk.data().values_size();
      if (samples_ > core_->options().max_upload_samples) {
        throw too_large("upload of more than " +
                        std::to_string(core_->options().max_upload_samples) +
                        " samples refused (the server's max_upload_samples)");
      }
      auto& values = request_.channels[it->second].values;
      values.insert(values.end(), chunk.data().values().begin(), chunk.data().values().end());
      return;
    }
    throw invalid_argument("part", "empty", "an UploadChunk carries metadata or data");
  }

  void check_complete() const {
    if (!have_metadata_) {
      throw invalid_argument("metadata", "missing", "an upload starts with UploadMetadata");
    }
  }

  void store() {
    const UploadResult result = core_->upload_measured(request_);
    to_proto(result.run, response_->mutable_run());
    to_proto(result.batch, response_->mutable_batch());
  }

 private:
  ServiceCore* core_;
  v1::UploadResponse* response_;
  bool have_metadata_ = false;
  UploadRequest request_;
  std::map<std::string, std::size_t> index_;
  std::int64_t samples_ = 0;
};

}  // namespace

RunsService::RunsService(ServiceCore& core, RunsServiceOptions options)
    : core_(core),
      options_(std::move(options)),
      pool_(static_cast<std::size_t>(std::max(1, options_.request_threads))) {}

RunsService::~RunsService() { stop(); }

void RunsService::stop() { pool_.join(); }

std::optional<grpc::Status> RunsService::refuse(grpc::CallbackServerContext* context) const {
  return check_bearer(context, options_.auth_token);
}

template <typename Work>
grpc::ServerUnaryReactor* RunsService::unary(grpc::CallbackServerContext* context, Work work) {
  return unary_on_pool(context, pool_, options_.auth_token, std::move(work));
}

grpc::ServerUnaryReactor* RunsService::SubmitRun(grpc::CallbackServerContext* context,
                                                 const v1::SubmitRunRequest* request,
                                                 v1::SubmitResponse* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.submit_run(from_proto(*request)), response);
  });
}

grpc::ServerUnaryReactor* RunsService::SubmitPair(grpc::CallbackServerContext* context,
                                                  const v1::SubmitPairRequest* request,
                                                  v1::SubmitResponse* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.submit_pair(from_proto(*request)), response);
  });
}

grpc::ServerUnaryReactor* RunsService::SubmitSweep(grpc::CallbackServerContext* context,
                                                   const v1::SubmitSweepRequest* request,
                                                   v1::SubmitResponse* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.submit_sweep(from_proto(*request)), response);
  });
}

grpc::ServerUnaryReactor* RunsService::GetRun(grpc::CallbackServerContext* context,
                                              const v1::GetRunRequest* request, v1::Run* response) {
  return unary(context,
               [this, request, response] { to_proto(core_.get_run(request->run_id()), response); });
}

grpc::ServerUnaryReactor* RunsService::ListRuns(grpc::CallbackServerContext* context,
                                                const v1::ListRunsRequest* request,
                                                v1::ListRunsResponse* response) {
  return unary(context, [this, request, response] {
    ListRunsRequest core_request;
    core_request.page_size = request->page_size();
    core_request.page_token = request->page_token();
    core_request.filter.state = from_proto(request->state());
    if (request->batch_id() != 0) core_request.filter.batch_id = request->batch_id();
    if (!request->case_name().empty()) core_request.filter.case_name = request->case_name();
    if (request->before_id() != 0) core_request.filter.before_id = request->before_id();
    core_request.order = from_proto(request->order());
    const RunPage page = core_.list_runs(core_request);
    for (const auto& run : page.runs) to_proto(run, response->add_runs());
    response->set_next_page_token(page.next_page_token);
  });
}

grpc::ServerUnaryReactor* RunsService::GetBatch(grpc::CallbackServerContext* context,
                                                const v1::GetBatchRequest* request,
                                                v1::Batch* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.get_batch(request->batch_id()), response);
  });
}

grpc::ServerUnaryReactor* RunsService::ListBatches(grpc::CallbackServerContext* context,
                                                   const v1::ListBatchesRequest* request,
                                                   v1::ListBatchesResponse* response) {
  return unary(context, [this, request, response] {
    ListBatchesRequest core_request;
    core_request.page_size = request->page_size();
    core_request.page_token = request->page_token();
    core_request.filter.state = from_proto(request->state());
    core_request.filter.kind = from_proto(request->kind());
    if (request->before_id() != 0) core_request.filter.before_id = request->before_id();
    core_request.order = from_proto(request->order());
    const BatchPage page = core_.list_batches(core_request);
    for (const auto& batch : page.batches) to_proto(batch, response->add_batches());
    response->set_next_page_token(page.next_page_token);
  });
}

grpc::ServerWriteReactor<v1::Run>* RunsService::WatchRun(grpc::CallbackServerContext* context,
                                                         const v1::WatchRunRequest* request) {
  const std::int64_t run_id = request->run_id();
  return new WatchReactor<RunRecord, v1::Run>(refuse(context), [&](WatchHub::RunCallback callback) {
    return core_.watch_run(run_id, std::move(callback));
  });
}

grpc::ServerWriteReactor<v1::Batch>* RunsService::WatchBatch(grpc::CallbackServerContext* context,
                                                             const v1::WatchBatchRequest* request) {
  const std::int64_t batch_id = request->batch_id();
  return new WatchReactor<BatchRecord, v1::Batch>(
      refuse(context), [&](WatchHub::BatchCallback callback) {
        return core_.watch_batch(batch_id, std::move(callback));
      });
}

grpc::ServerUnaryReactor* RunsService::CancelRun(grpc::CallbackServerContext* context,
                                                 const v1::CancelRunRequest* request,
                                                 v1::Run* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.cancel_run(request->run_id()), response);
  });
}

grpc::ServerUnaryReactor* RunsService::CancelBatch(grpc::CallbackServerContext* context,
                                                   const v1::CancelBatchRequest* request,
                                                   v1::Batch* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.cancel_batch(request->batch_id()), response);
  });
}

grpc::ServerUnaryReactor* RunsService::ListChannels(grpc::CallbackServerContext* context,
                                                    const v1::ListChannelsRequest* request,
                                                    v1::ListChannelsResponse* response) {
  return unary(context, [this, request, response] {
    for (const auto& info : core_.run_channels(request->run_id())) {
      to_proto(info, response->add_channels());
    }
  });
}

// Both series streams: on a pool thread, the selected channels (all that list_names gives
// when the selection names none) are read with read_channel and chunked, then written.
template <typename ListNames, typename ReadChannel>
grpc::ServerWriteReactor<v1::SeriesChunk>* RunsService::stream_chunks(
    grpc::CallbackServerContext* context, const v1::SeriesSelection* selection,
    ListNames list_names, ReadChannel read_channel) {
  auto* writer = new ChunkWriter();
  if (auto refused = refuse(context)) {
    writer->Finish(*refused);
    return writer;
  }
  boost::asio::post(pool_, [writer, selection, list_names, read_channel] {
    std::vector<v1::SeriesChunk> chunks;
    const grpc::Status status = status_of([&] {
      const int chunk_samples = chunk_samples_of(*selection);
      std::vector<std::string> names(selection->channels().begin(), selection->channels().end());
      if (names.empty()) {
        for (const auto& info : list_names()) names.push_back(info.name);
      }
      for (const auto& name : names) {
        append_chunks(read_channel(name, window_of(*selection)), chunk_samples, chunks);
      }
    });
    if (status.ok()) {
      writer->start(std::move(chunks));
    } else {
      writer->Finish(status);
    }
  });
  return writer;
}

grpc::ServerWriteReactor<v1::SeriesChunk>* RunsService::StreamSeries(
    grpc::CallbackServerContext* context, const v1::StreamSeriesRequest* request) {
  return stream_chunks(
      context, &request->selection(),
      [this, request] { return core_.run_channels(request->run_id()); },
      [this, request](const std::string& name, const ChannelWindow& window) {
        return core_.read_run_channel(request->run_id(), name, window);
      });
}

grpc::ServerUnaryReactor* RunsService::GetDecomposition(grpc::CallbackServerContext* context,
                                                        const v1::GetDecompositionRequest* request,
                                                        v1::Decomposition* response) {
  return unary(context, [this, request, response] {
    decomposition_to_proto(core_, request->batch_id(), request->group_index(), response);
  });
}

grpc::ServerUnaryReactor* RunsService::CompareRuns(grpc::CallbackServerContext* context,
                                                   const v1::CompareRunsRequest* request,
                                                   v1::CompareRunsResponse* response) {
  return unary(context, [this, request, response] {
    for (const auto& comparison : core_.compare_runs(from_proto(*request))) {
      to_proto(comparison, response->add_comparisons());
    }
  });
}

grpc::ServerUnaryReactor* RunsService::CompareDecompositions(
    grpc::CallbackServerContext* context, const v1::CompareDecompositionsRequest* request,
    v1::CompareDecompositionsResponse* response) {
  return unary(context, [this, request, response] {
    for (const auto& part : core_.compare_decompositions(from_proto(*request))) {
      to_proto(part, response->add_parts());
    }
  });
}

grpc::ServerUnaryReactor* RunsService::Delete(grpc::CallbackServerContext* context,
                                              const v1::DeleteRequest* request,
                                              v1::DeletionReport* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.delete_runs(from_proto(*request)), response);
  });
}

grpc::ServerUnaryReactor* RunsService::Prune(grpc::CallbackServerContext* context,
                                             const v1::PruneRequest* request,
                                             v1::DeletionReport* response) {
  return unary(context, [this, request, response] {
    to_proto(core_.prune(from_proto(*request)), response);
  });
}

grpc::ServerUnaryReactor* RunsService::GetSpectra(grpc::CallbackServerContext* context,
                                                  const v1::GetSpectraRequest* request,
                                                  v1::SpectraResponse* response) {
  return unary(context, [this, request, response] {
    SpectraRequest core_request;
    core_request.batch_id = request->batch_id();
    core_request.group_index = request->group_index();
    core_request.run_id = request->run_id();
    core_request.channels.assign(request->channels().begin(), request->channels().end());
    core_request.max_frequency_hz = request->max_frequency_hz();
    for (const auto& spectrum : core_.spectra(core_request)) {
      to_proto(spectrum, response->add_spectra());
    }
  });
}

grpc::ServerWriteReactor<v1::SeriesChunk>* RunsService::StreamDecomposition(
    grpc::CallbackServerContext* context, const v1::StreamDecompositionRequest* request) {
  return stream_chunks(
      context, &request->selection(),
      [this, request] {
        return core_.decomposition_parts(request->batch_id(), request->group_index());
      },
      [this, request](const std::string& name, const ChannelWindow& window) {
        return core_.read_decomposition_part(request->batch_id(), request->group_index(), name,
                                             window);
      });
}

grpc::ServerReadReactor<v1::UploadChunk>* RunsService::UploadMeasuredRun(
    grpc::CallbackServerContext* context, v1::UploadResponse* response) {
  if (auto refused = refuse(context)) return refusing_reader<v1::UploadChunk>(*refused);
  return new PooledReader<v1::UploadChunk, UploadSink>(pool_, UploadSink(core_, response));
}

}  // namespace basintwin::server
