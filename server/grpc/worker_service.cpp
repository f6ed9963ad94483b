#include "server/grpc/worker_service.hpp"

#include <boost/asio/post.hpp>
#include <map>
#include <vector>

#include "server/api/convert.hpp"
#include "server/common/log.hpp"
#include "server/grpc/auth.hpp"
#include "server/grpc/reactors.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

namespace {

std::string worker_text(const v1::WorkerIdentity& worker) {
  std::string text = worker.host().empty() ? "unknown-host" : worker.host().substr(0, 200);
  if (worker.pid() > 0) text += " pid " + std::to_string(worker.pid());
  return text;
}

void check_lease_fields(std::int64_t run_id, const std::string& lease_id) {
  if (run_id <= 0) throw invalid_argument("run_id", std::to_string(run_id), "must be > 0");
  if (lease_id.empty()) {
    throw invalid_argument("lease_id", "''", "every call under a lease carries its lease_id");
  }
}

void to_proto(const LeaseState& state, v1::LeaseStatusResponse* out) {
  out->set_cancelled(state.cancelled);
  out->set_lease_expires_at_unix_ms(state.expires_at);
}

// ChannelUploadChunk messages (a PooledReader's sink), each checked as it arrives; the
// channels are staged on the request pool once the client has sent them all.
class UploadChannelsSink {
 public:
  UploadChannelsSink(ServiceCore& core, v1::UploadChannelsResponse* response)
      : core_(&core), response_(response) {}

  void absorb(const v1::ChannelUploadChunk& chunk) {
    if (chunks_ == 0) {
      check_lease_fields(chunk.run_id(), chunk.lease_id());
      run_id_ = chunk.run_id();
      lease_id_ = chunk.lease_id();
    } else if (chunk.run_id() != run_id_ || chunk.lease_id() != lease_id_) {
      throw invalid_argument("run_id, lease_id",
                             std::to_string(chunk.run_id()) + ", " + chunk.lease_id(),
                             "every chunk of a stream carries the run and lease of its first (" +
                                 std::to_string(run_id_) + ")");
    }
    ++chunks_;
    const std::string& name = chunk.channel();
    if (name.empty()) throw invalid_argument("channel", "''", "must name the channel");
    if (chunk.values_size() > kMaxUploadChunkSamples) {
      throw invalid_argument(
          "values", std::to_string(chunk.values_size()) + " samples",
          "at most " + std::to_string(kMaxUploadChunkSamples) + " samples per chunk");
    }
    if (chunk.total_samples() < 0) {
      throw invalid_argument("total_samples", std::to_string(chunk.total_samples()),
                             "must be >= 0");
    }
    auto [it, fresh] = index_.try_emplace(name, channels_.size());
    if (fresh) {
      if (chunk.total_samples() > core_->options().max_upload_samples) {
        throw too_large("channel " + name + " of " + std::to_string(chunk.total_samples()) +
                        " samples exceeds the server's max_upload_samples of " +
                        std::to_string(core_->options().max_upload_samples));
      }
      channels_.push_back({name, chunk.start_time_s(), chunk.dt_s(), {}});
      totals_.push_back(chunk.total_samples());
      channels_.back().values.reserve(static_cast<std::size_t>(chunk.total_samples()));
    }
    Channel& channel = channels_[it->second];
    const std::int64_t have = static_cast<std::int64_t>(channel.values.size());
    if (chunk.total_samples() != totals_[it->second] ||
        chunk.start_time_s() != channel.start_time || chunk.dt_s() != channel.dt) {
      throw invalid_argument("channel", "'" + name + "'",
                             "every chunk of a channel carries the same start_time_s, dt_s and "
                             "total_samples");
    }
    if (chunk.first_index() != have) {
      throw invalid_argument("first_index", std::to_string(chunk.first_index()),
                             "channel " + name + " continues at sample " + std::to_string(have) +
                                 " (chunks of a channel come in order)");
    }
    if (have + chunk.values_size() > totals_[it->second]) {
      throw invalid_argument("values", std::to_string(chunk.values_size()) + " samples",
                             "channel " + name + " has " + std::to_string(have) + " of its " +
                                 std::to_string(totals_[it->second]) + " samples already");
    }
    samples_ += chunk.values_size();
    if (samples_ > core_->options().max_upload_samples) {
      throw too_large("upload of more than " + std::to_string(core_->options().max_upload_samples) +
                      " samples refused (the server's max_upload_samples)");
    }
    channel.values.insert(channel.values.end(), chunk.values().begin(), chunk.values().end());
  }

  void check_complete() const {
    if (chunks_ == 0) throw invalid_argument("chunks", "none", "an upload sends a channel");
    for (std::size_t c = 0; c < channels_.size(); ++c) {
      const auto have = static_cast<std::int64_t>(channels_[c].values.size());
      if (have != totals_[c]) {
        throw invalid_argument(
            "total_samples", std::to_string(totals_[c]),
            "channel " + channels_[c].name + " ended after " + std::to_string(have) + " samples");
      }
    }
  }

  void store() {
    core_->stage_channels(run_id_, lease_id_, channels_);
    response_->set_channels(static_cast<int>(channels_.size()));
    response_->set_samples(samples_);
  }

 private:
  ServiceCore* core_;
  v1::UploadChannelsResponse* response_;
  std::int64_t chunks_ = 0;
  std::int64_t run_id_ = 0;
  std::string lease_id_;
  std::map<std::string, std::size_t> index_;
  std::vector<Channel> channels_;
  std::vector<std::int64_t> totals_;
  std::int64_t samples_ = 0;
};

}  // namespace

WorkerService::WorkerService(ServiceCore& core, WorkerServiceOptions options)
    : core_(core),
      options_(std::move(options)),
      pool_(static_cast<std::size_t>(std::max(1, options_.request_threads))) {}

WorkerService::~WorkerService() { stop(); }

void WorkerService::stop() { pool_.join(); }

template <typename Work>
grpc::ServerUnaryReactor* WorkerService::unary(grpc::CallbackServerContext* context, Work work) {
  return unary_on_pool(context, pool_, options_.auth_token, std::move(work));
}

grpc::ServerUnaryReactor* WorkerService::LeaseRun(grpc::CallbackServerContext* context,
                                                  const v1::LeaseRunRequest* request,
                                                  v1::LeaseRunResponse* response) {
  return unary(context, [this, request, response] {
    if (request->run_id() < 0) {
      throw invalid_argument("run_id", std::to_string(request->run_id()),
                             "must be > 0, or 0 for the first QUEUED run");
    }
    const double ttl_s = request->lease_ttl_s();
    if (!(ttl_s >= 0.0) || !std::isfinite(ttl_s)) {
      throw invalid_argument("lease_ttl_s", format_number(ttl_s),
                             "must be a finite number of seconds >= 0 (0: the server's default)");
    }
    std::optional<std::chrono::milliseconds> ttl;
    if (ttl_s > 0.0) ttl = std::chrono::milliseconds(static_cast<std::int64_t>(ttl_s * 1000.0));
    std::optional<std::int64_t> run_id;
    if (request->run_id() > 0) run_id = request->run_id();
    const std::string worker = worker_text(request->worker());
    const auto lease = core_.lease_run(run_id, worker, ttl);
    if (!lease) {
      response->set_leased(false);
      return;
    }
    log_line("workers", "run " + std::to_string(lease->run.id) + " (" + lease->run.case_name +
                            ") leased to " + worker + ", attempt " +
                            std::to_string(lease->run.attempts));
    response->set_leased(true);
    to_proto(lease->run, response->mutable_run());
    response->set_lease_id(lease->lease_id);
    response->set_lease_ttl_s(static_cast<double>(lease->ttl.count()) / 1000.0);
    response->set_lease_expires_at_unix_ms(lease->expires_at);
  });
}

grpc::ServerUnaryReactor* WorkerService::RenewLease(grpc::CallbackServerContext* context,
                                                    const v1::RenewLeaseRequest* request,
                                                    v1::LeaseStatusResponse* response) {
  return unary(context, [this, request, response] {
    check_lease_fields(request->run_id(), request->lease_id());
    to_proto(core_.renew_lease(request->run_id(), request->lease_id()), response);
  });
}

grpc::ServerUnaryReactor* WorkerService::ReportProgress(grpc::CallbackServerContext* context,
                                                        const v1::ReportProgressRequest* request,
                                                        v1::LeaseStatusResponse* response) {
  return unary(context, [this, request, response] {
    check_lease_fields(request->run_id(), request->lease_id());
    if (!std::isfinite(request->fraction())) {
      throw invalid_argument("fraction", format_number(request->fraction()),
                             "must be a finite fraction in [0, 1]");
    }
    to_proto(core_.renew_lease(request->run_id(), request->lease_id(), request->fraction()),
             response);
  });
}

grpc::ServerReadReactor<v1::ChannelUploadChunk>* WorkerService::UploadChannels(
    grpc::CallbackServerContext* context, v1::UploadChannelsResponse* response) {
  if (auto refused = check_bearer(context, options_.auth_token)) {
    return refusing_reader<v1::ChannelUploadChunk>(*refused);
  }
  return new PooledReader<v1::ChannelUploadChunk, UploadChannelsSink>(
      pool_, UploadChannelsSink(core_, response));
}

grpc::ServerUnaryReactor* WorkerService::CompleteRun(grpc::CallbackServerContext* context,
                                                     const v1::CompleteRunRequest* request,
                                                     v1::CompleteRunResponse* response) {
  return unary(context, [this, request, response] {
    check_lease_fields(request->run_id(), request->lease_id());
    const std::vector<std::string> names(request->channels().begin(), request->channels().end());
    const RunRecord run = core_.complete_leased(request->run_id(), request->lease_id(), names,
                                                request->engine_version());
    log_line("workers", "run " + std::to_string(run.id) + " SUCCEEDED on " + run.lease_worker);
    to_proto(run, response->mutable_run());
  });
}

grpc::ServerUnaryReactor* WorkerService::FailRun(grpc::CallbackServerContext* context,
                                                 const v1::FailRunRequest* request,
                                                 v1::FailRunResponse* response) {
  return unary(context, [this, request, response] {
    check_lease_fields(request->run_id(), request->lease_id());
    const RunRecord run = core_.fail_leased(request->run_id(), request->lease_id(),
                                            request->error(), request->give_back());
    log_line("workers", "run " + std::to_string(run.id) + " " +
                            (request->give_back() ? "given back by " : "FAILED on ") +
                            run.lease_worker + (run.error.empty() ? "" : ": " + run.error) +
                            " (now " + std::string(to_string(run.state)) + ")");
    to_proto(run, response->mutable_run());
  });
}

}  // namespace basintwin::server
