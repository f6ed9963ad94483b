#include "server/grpc/runs_service.hpp"

#include <bit>
#include <boost/asio/post.hpp>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>

#include "server/api/convert.hpp"
#include "server/api/series_wire.hpp"
#include "server/grpc/auth.hpp"
#include "server/grpc/reactors.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

// Buffers for whole channels read from the store, given back when the last message that
// refers to one is released, and handed out again: a fetch then writes into memory that is
// already mapped instead of fresh pages (the allocator gives a freed 96 KiB buffer back to
// the system, and a first touch of each page costs a fault: an eighth of a fetch's CPU).
// Keeps at most kKeepBytes of idle buffers.
class SampleBufferPool : public std::enable_shared_from_this<SampleBufferPool> {
 public:
  static constexpr std::size_t kKeepBytes = 64u << 20;

  // A buffer of at least `size` bytes (not zero-filled).
  std::shared_ptr<std::uint8_t[]> acquire(std::size_t size) {
    // Sizes rounded up to 64 KiB, so that channels of about the same length share buffers.
    const std::size_t capacity = std::max<std::size_t>(1, (size + 0xffff) & ~std::size_t{0xffff});
    std::unique_ptr<std::uint8_t[]> buffer;
    {
      std::lock_guard lock(mutex_);
      const auto it = idle_.find(capacity);
      if (it != idle_.end()) {
        buffer = std::move(it->second);
        idle_.erase(it);
        idle_bytes_ -= capacity;
      }
    }
    if (!buffer) buffer = std::make_unique_for_overwrite<std::uint8_t[]>(capacity);
    std::weak_ptr<SampleBufferPool> pool = weak_from_this();
    return {buffer.release(), [pool, capacity](std::uint8_t* released) {
              std::unique_ptr<std::uint8_t[]> owned(released);
              if (auto alive = pool.lock()) alive->give_back(std::move(owned), capacity);
            }};
  }

 private:
  void give_back(std::unique_ptr<std::uint8_t[]> buffer, std::size_t capacity) {
    std::lock_guard lock(mutex_);
    if (idle_bytes_ + capacity > kKeepBytes) return;  // freed
    idle_.emplace(capacity, std::move(buffer));
    idle_bytes_ += capacity;
  }

  std::mutex mutex_;
  std::multimap<std::size_t, std::unique_ptr<std::uint8_t[]>> idle_;
  std::size_t idle_bytes_ = 0;
};

namespace {

// Samples per streamed chunk, chosen by bytes: a message of up to 512 KiB of samples
// (65536 float64) by default, so a 12,001-sample channel is one message. The samples are
// not copied into the message (below), so a bigger message costs nothing more to build and
// saves one write round per chunk; 512 KiB stays far below the message size limits (4 MiB
// a client accepts by default).
constexpr int kMaxChunkSamples = 65536;
constexpr int kDefaultChunkBytes = 512 * 1024;
constexpr int kDefaultChunkSamples = kDefaultChunkBytes / 8;
static_assert(kDefaultChunkSamples <= kMaxChunkSamples);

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

// A channel's samples as little-endian float64 bytes, kept alive by `owner` for as long as
// a message refers to them.
struct SampleBytes {
  std::shared_ptr<const void> owner;
  std::span<const std::uint8_t> bytes;
};

// A windowed or decimated read (decoded by the core) as bytes: the vector itself on a
// little-endian host, an encoded copy otherwise.
SampleBytes bytes_of(std::vector<double> values) {
  if constexpr (std::endian::native == std::endian::little) {
    auto owned = std::make_shared<std::vector<double>>(std::move(values));
    const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(owned->data()),
                                              owned->size() * sizeof(double));
    return {std::move(owned), bytes};
  } else {
    auto owned = std::make_shared<std::vector<std::uint8_t>>(encode_float64_le(values));
    const std::span<const std::uint8_t> bytes(owned->data(), owned->size());
    return {std::move(owned), bytes};
  }
}

// A slice that refers to bytes of `samples` without copying them; it holds a reference to
// their owner until gRPC releases the slice (which may be after the write completed).
grpc::Slice referring_slice(const SampleBytes& samples, std::size_t offset, std::size_t size) {
  auto* owner = new std::shared_ptr<const void>(samples.owner);
  return grpc::Slice(
      const_cast<std::uint8_t*>(samples.bytes.data() + offset), size,
      [](void* held) { delete static_cast<std::shared_ptr<const void>*>(held); }, owner);
}

// The serialised SeriesChunks of one channel, chunk_samples samples each (one empty chunk
// for an empty channel): a header and a trailer copied, the samples referred to.
void append_chunks(const std::string& name, double start_time, double dt,
                   const SampleBytes& samples, int chunk_samples,
                   std::vector<grpc::ByteBuffer>& messages) {
  const auto total = static_cast<std::int64_t>(samples.bytes.size() / 8);
  std::int64_t first = 0;
  do {
    const std::int64_t end = std::min<std::int64_t>(total, first + chunk_samples);
    SeriesChunkFields fields;
    fields.channel = name;
    fields.start_time_s = start_time;
    fields.dt_s = dt;
    fields.first_index = first;
    fields.value_count = static_cast<std::size_t>(end - first);
    fields.last = end == total;
    fields.total_samples = total;
    const SeriesChunkFrame frame = series_chunk_frame(fields);
    grpc::Slice slices[3];
    std::size_t count = 0;
    slices[count++] = grpc::Slice(frame.head);
    if (end > first) {
      slices[count++] = referring_slice(samples, static_cast<std::size_t>(first) * 8,
                                        static_cast<std::size_t>(end - first) * 8);
    }
    if (!frame.tail.empty()) slices[count++] = grpc::Slice(frame.tail);
    messages.emplace_back(slices, count);
    first = end;
  } while (first < total);
}

// Writes messages as they are pushed (from the request pool, while the rest is still being
// read), one write in flight at a time, and finishes once the producer closed the stream
// with a status, after every queued message (each was complete and verified when pushed;
// with an OK status the last one goes out with it). A client that stopped reading drops
// the queue. The
// producer and gRPC both hold it: it deletes itself once gRPC is done with it (OnDone) and
// the producer closed it, so a push after the client left is harmless.
class ChunkWriter final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  // Thread-safe; starts a write at once when none is in flight.
  void push(std::vector<grpc::ByteBuffer> messages) {
    std::unique_lock lock(mutex_);
    if (finished_) return;
    for (auto& message : messages) queue_.push_back(std::move(message));
    proceed(lock);
  }
  // No more pushes. The producer's last call.
  void close(grpc::Status status) {
    std::unique_lock lock(mutex_);
    closed_ = std::move(status);
    proceed(lock);
    release(lock);
  }
  void OnWriteDone(bool ok) override {
    std::unique_lock lock(mutex_);
    writing_ = false;
    if (!ok) {
      queue_.clear();
      finish(lock, grpc::Status(grpc::StatusCode::CANCELLED, "the client stopped reading"));
      return;
    }
    proceed(lock);
  }
  void OnDone() override {
    std::unique_lock lock(mutex_);
    release(lock);
  }

 private:
  // Starts the next write, or finishes, as the state allows. gRPC's calls are made without
  // the lock held (a reaction may run on another thread at once).
  void proceed(std::unique_lock<std::mutex>& lock) {
    if (finished_ || writing_) return;
    if (queue_.empty()) {
      if (closed_) finish(lock, *closed_);
      return;
    }
    current_ = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    if (queue_.empty() && closed_ && closed_->ok()) {
      finished_ = true;
      lock.unlock();
      StartWriteAndFinish(&current_, grpc::WriteOptions(), grpc::Status::OK);
      lock.lock();
      return;
    }
    lock.unlock();
    StartWrite(&current_);
    lock.lock();
  }
  void finish(std::unique_lock<std::mutex>& lock, const grpc::Status& status) {
    if (finished_) return;
    finished_ = true;
    lock.unlock();
    Finish(status);
    lock.lock();
  }
  void release(std::unique_lock<std::mutex>& lock) {
    if (--holders_ > 0) return;
    lock.unlock();
    delete this;
  }

  std::mutex mutex_;
  std::deque<grpc::ByteBuffer> queue_;
  grpc::ByteBuffer current_;  // the message being written
  bool writing_ = false;
  bool finished_ = false;
  std::optional<grpc::Status> closed_;
  int holders_ = 2;  // the producer and gRPC
};

// The request of a raw method, parsed (INVALID_ARGUMENT when it is not one).
template <typename Request>
Request parse_request(const grpc::ByteBuffer& buffer) {
  grpc::ByteBuffer copy(buffer);  // shares the slices; Deserialize consumes its argument
  Request request;
  if (!grpc::SerializationTraits<Request>::Deserialize(&copy, &request).ok()) {
    throw invalid_argument("request", "unparseable bytes",
                           "a serialised " + std::string(Request::descriptor()->full_name()));
  }
  return request;
}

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
      buffers_(std::make_shared<SampleBufferPool>()),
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

// Both series streams: on a pool thread, the selected channels (all when the selection names
// none) are read and framed, then written. A whole channel (no window, no decimation) is
// read with read_whole (every selected channel in one store snapshot, its stored bytes
// straight into a buffer the messages refer to); a window with read_window, by name.
template <typename Request, typename ListNames, typename ReadWhole, typename ReadWindow>
grpc::ServerWriteReactor<grpc::ByteBuffer>* RunsService::stream_chunks(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request, ListNames list_names,
    ReadWhole read_whole, ReadWindow read_window) {
  auto* writer = new ChunkWriter();
  if (auto refused = refuse(context)) {
    writer->close(*refused);
    return writer;
  }
  Request parsed;
  if (const grpc::Status status = status_of([&] { parsed = parse_request<Request>(*request); });
      !status.ok()) {
    writer->close(status);
    return writer;
  }
  boost::asio::post(pool_, [writer, context, buffers = buffers_, parsed = std::move(parsed),
                            list_names, read_whole, read_window] {
    if (context->IsCancelled()) {
      writer->close(grpc::Status::CANCELLED);
      return;
    }
    writer->close(status_of([&] {
      const v1::SeriesSelection& selection = parsed.selection();
      const int chunk_samples = chunk_samples_of(selection);
      const std::vector<std::string> names(selection.channels().begin(),
                                           selection.channels().end());
      const ChannelWindow window = window_of(selection);
      if (window.decimation == 1 && !window.start_time && !window.end_time) {
        // Each channel's bytes go from the store into a pooled buffer and, once verified,
        // out in messages that refer to that buffer, while the next channel is read.
        SampleBytes current;
        Store::ChannelBytesSink sink;
        sink.place = [&](const ChannelInfo& info) {
          const auto size = static_cast<std::size_t>(info.sample_count) * 8;
          std::shared_ptr<std::uint8_t[]> buffer = buffers->acquire(size);
          current = {buffer, std::span<const std::uint8_t>(buffer.get(), size)};
          return std::span<std::uint8_t>(buffer.get(), size);
        };
        sink.verified = [&](const ChannelInfo& info) {
          std::vector<grpc::ByteBuffer> messages;
          append_chunks(info.name, info.start_time, info.dt, current, chunk_samples, messages);
          current = {};
          writer->push(std::move(messages));
        };
        read_whole(parsed, names, sink);
        return;
      }
      std::vector<std::string> selected = names;
      if (selected.empty()) {
        for (const auto& info : list_names(parsed)) selected.push_back(info.name);
      }
      for (const auto& name : selected) {
        Channel channel = read_window(parsed, name, window);
        std::vector<grpc::ByteBuffer> messages;
        append_chunks(channel.name, channel.start_time, channel.dt,
                      bytes_of(std::move(channel.values)), chunk_samples, messages);
        writer->push(std::move(messages));
      }
    }));
  });
  return writer;
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* RunsService::StreamSeries(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  return stream_chunks<v1::StreamSeriesRequest>(
      context, request,
      [this](const v1::StreamSeriesRequest& parsed) { return core_.run_channels(parsed.run_id()); },
      [this](const v1::StreamSeriesRequest& parsed, const std::vector<std::string>& names,
             const Store::ChannelBytesSink& sink) {
        return core_.read_whole_run_channels(parsed.run_id(), names, sink);
      },
      [this](const v1::StreamSeriesRequest& parsed, const std::string& name,
             const ChannelWindow& window) {
        return core_.read_run_channel(parsed.run_id(), name, window);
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

grpc::ServerWriteReactor<grpc::ByteBuffer>* RunsService::StreamDecomposition(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  return stream_chunks<v1::StreamDecompositionRequest>(
      context, request,
      [this](const v1::StreamDecompositionRequest& parsed) {
        return core_.decomposition_parts(parsed.batch_id(), parsed.group_index());
      },
      [this](const v1::StreamDecompositionRequest& parsed, const std::vector<std::string>& names,
             const Store::ChannelBytesSink& sink) {
        return core_.read_whole_decomposition_parts(parsed.batch_id(), parsed.group_index(), names,
                                                    sink);
      },
      [this](const v1::StreamDecompositionRequest& parsed, const std::string& name,
             const ChannelWindow& window) {
        return core_.read_decomposition_part(parsed.batch_id(), parsed.group_index(), name, window);
      });
}

grpc::ServerReadReactor<v1::UploadChunk>* RunsService::UploadMeasuredRun(
    grpc::CallbackServerContext* context, v1::UploadResponse* response) {
  if (auto refused = refuse(context)) return refusing_reader<v1::UploadChunk>(*refused);
  return new PooledReader<v1::UploadChunk, UploadSink>(pool_, UploadSink(core_, response));
}

}  // namespace basintwin::server
