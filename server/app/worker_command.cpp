#include "server/app/worker_command.hpp"

#include <grpc/support/log.h>
#include <grpcpp/grpcpp.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "basintwin/v1/worker.grpc.pb.h"
#include "server/common/log.hpp"
#include "server/net/bearer.hpp"

namespace basintwin::server {

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Samples per uploaded chunk: the protocol's maximum, 512 KiB of float64.
constexpr std::int64_t kChunkSamples = 65536;
// How long --run keeps trying to reach the server for its lease.
constexpr auto kLeaseRunPatience = 60s;

int code(WorkerExit exit) { return static_cast<int>(exit); }

std::string seconds_text(double seconds) {
  std::ostringstream text;
  text << seconds;
  return text.str();
}

bool retryable(const grpc::Status& status) {
  return status.error_code() == grpc::StatusCode::UNAVAILABLE ||
         status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED;
}

std::string describe(const grpc::Status& status) {
  static const char* const kNames[] = {"OK",
                                       "CANCELLED",
                                       "UNKNOWN",
                                       "INVALID_ARGUMENT",
                                       "DEADLINE_EXCEEDED",
                                       "NOT_FOUND",
                                       "ALREADY_EXISTS",
                                       "PERMISSION_DENIED",
                                       "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION",
                                       "ABORTED",
                                       "OUT_OF_RANGE",
                                       "UNIMPLEMENTED",
                                       "INTERNAL",
                                       "UNAVAILABLE",
                                       "DATA_LOSS",
                                       "UNAUTHENTICATED"};
  const int index = static_cast<int>(status.error_code());
  const std::string name = index >= 0 && index <= 16 ? kNames[index] : "UNKNOWN";
  return name + (status.error_message().empty() ? "" : ": " + status.error_message());
}

void quiet_grpc_log(gpr_log_func_args* /*args*/) {}

// SIGTERM and SIGINT, waited for on a thread of their own (blocked everywhere else).
class StopSignal {
 public:
  StopSignal() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
    std::thread([this] {
      int number = 0;
      sigwait(&signals_, &number);
      log_line("worker", std::string(number == SIGINT ? "SIGINT" : "SIGTERM") +
                             ": stopping (a run in progress is given back to the queue)");
      {
        std::lock_guard lock(mutex_);
        stopped_ = true;
      }
      wake_.notify_all();
    }).detach();
  }
  bool stopped() const {
    std::lock_guard lock(mutex_);
    return stopped_;
  }
  // Sleeps for `pause` unless a signal comes first; true when stopped.
  bool sleep_for(std::chrono::milliseconds pause) {
    std::unique_lock lock(mutex_);
    return wake_.wait_for(lock, pause, [this] { return stopped_; });
  }

 private:
  sigset_t signals_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopped_ = false;
};

std::shared_ptr<grpc::ChannelCredentials> credentials(const WorkerOptions& options) {
  if (options.tls_ca_file.empty()) return grpc::InsecureChannelCredentials();
  std::ifstream in(options.tls_ca_file);
  if (!in) {
    throw std::invalid_argument("tls-ca = " + options.tls_ca_file.string() + ": cannot read it");
  }
  std::stringstream pem;
  pem << in.rdbuf();
  if (pem.str().find("-----BEGIN CERTIFICATE-----") == std::string::npos) {
    throw std::invalid_argument("tls-ca = " + options.tls_ca_file.string() +
                                ": must be a PEM file of CA certificates");
  }
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = pem.str();
  return grpc::SslCredentials(ssl);
}

enum class Outcome {
  kSucceeded,
  kFailed,
  kCancelled,
  kLost,
  kUnavailable,
  kGivenBack,
  kUnauthenticated
};

class Worker {
 public:
  Worker(const WorkerOptions& options, RunEngine& engine, StopSignal& stop)
      : options_(options), engine_(engine), stop_(stop) {
    if (options.server.empty() || options.server.find(':') == std::string::npos) {
      throw std::invalid_argument("server = '" + options.server +
                                  "': must be HOST:PORT, e.g. 127.0.0.1:50051");
    }
    if (!options.token_file.empty()) {
      token_ = read_bearer_token_file(options.token_file, "token-file");
    }
    grpc::ChannelArguments arguments;
    arguments.SetMaxSendMessageSize(16 * 1024 * 1024);
    arguments.SetMaxReceiveMessageSize(16 * 1024 * 1024);
    // Reconnect quickly to a server that restarts (gRPC's default backoff grows to 2 min).
    arguments.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
    arguments.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
    arguments.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
    channel_ = grpc::CreateCustomChannel(options.server, credentials(options), arguments);
    workers_ = v1::WorkerService::NewStub(channel_);
    runs_ = v1::Runs::NewStub(channel_);
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    identity_.set_host(host);
    identity_.set_pid(getpid());
    identity_.set_version("engine " + engine.version());
  }

  int run_one(std::int64_t run_id) {
    v1::LeaseRunResponse lease;
    const grpc::Status status = lease_run(run_id, Clock::now() + kLeaseRunPatience, &lease);
    if (!status.ok()) {
      log_line("worker", "cannot lease run " + std::to_string(run_id) + ": " + describe(status));
      switch (status.error_code()) {
        case grpc::StatusCode::NOT_FOUND:
          return code(WorkerExit::kNotFound);
        case grpc::StatusCode::FAILED_PRECONDITION:
          return code(WorkerExit::kLeaseLost);
        case grpc::StatusCode::UNAUTHENTICATED:
          return code(WorkerExit::kUnauthenticated);
        case grpc::StatusCode::INVALID_ARGUMENT:
          return code(WorkerExit::kBadOption);
        case grpc::StatusCode::UNAVAILABLE:
        case grpc::StatusCode::DEADLINE_EXCEEDED:
          return code(WorkerExit::kUnavailable);
        default:
          return code(WorkerExit::kError);
      }
    }
    switch (execute(lease)) {
      case Outcome::kSucceeded:
        return code(WorkerExit::kSucceeded);
      case Outcome::kFailed:
        return code(WorkerExit::kRunFailed);
      case Outcome::kCancelled:
        return code(WorkerExit::kCancelled);
      case Outcome::kLost:
        return code(WorkerExit::kLeaseLost);
      case Outcome::kUnavailable:
        return code(WorkerExit::kUnavailable);
      case Outcome::kGivenBack:
        return code(WorkerExit::kGivenBack);
      case Outcome::kUnauthenticated:
        return code(WorkerExit::kUnauthenticated);
    }
    return code(WorkerExit::kError);
  }

  int pull() {
    log_line("worker",
             "pulling runs from " + options_.server +
                 (options_.idle_exit_s > 0
                      ? " (exit when idle for " + seconds_text(options_.idle_exit_s) + " s)"
                      : std::string()));
    auto idle_since = Clock::now();
    int executed = 0;
    while (!stop_.stopped()) {
      v1::LeaseRunResponse lease;
      // Without a lease there is nothing to lose by waiting: retry until stopped.
      const grpc::Status status = lease_run(0, Clock::time_point::max(), &lease);
      if (!status.ok()) {
        if (stop_.stopped()) break;
        log_line("worker", "LeaseRun: " + describe(status));
        if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
          return code(WorkerExit::kUnauthenticated);
        }
        if (status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
          return code(WorkerExit::kBadOption);
        }
        stop_.sleep_for(1000ms);
        continue;
      }
      if (lease.leased()) {
        ++executed;
        const Outcome outcome = execute(lease);
        if (outcome == Outcome::kUnauthenticated) return code(WorkerExit::kUnauthenticated);
        if (outcome == Outcome::kGivenBack) break;
        idle_since = Clock::now();
        continue;
      }
      const double idle_s = std::chrono::duration<double>(Clock::now() - idle_since).count();
      if (options_.idle_exit_s > 0 && idle_s >= options_.idle_exit_s) {
        log_line("worker", "idle for " + seconds_text(options_.idle_exit_s) + " s after " +
                               std::to_string(executed) + " run(s); exiting");
        return code(WorkerExit::kSucceeded);
      }
      stop_.sleep_for(std::chrono::milliseconds(static_cast<long>(options_.poll_s * 1000.0)));
    }
    log_line("worker", "stopped after " + std::to_string(executed) + " run(s)");
    return code(WorkerExit::kSucceeded);
  }

 private:
  void prepare(grpc::ClientContext& context) const {
    context.set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::milliseconds(static_cast<long>(options_.call_timeout_s * 1000.0)));
    if (!token_.empty()) context.AddMetadata("authorization", "Bearer " + token_);
  }

  // Calls `call` (which fills the context it is given) until it returns anything but
  // UNAVAILABLE or DEADLINE_EXCEEDED, with backoff, up to `until`. `what` names the call in
  // the log. `until_stopped` also gives up once a signal asked the worker to stop.
  template <typename Call>
  grpc::Status with_retry(const char* what, Clock::time_point until, Call&& call,
                          bool until_stopped = false) {
    auto backoff = 100ms;
    bool logged = false;
    for (;;) {
      grpc::ClientContext context;
      prepare(context);
      const grpc::Status status = call(context);
      if (!retryable(status)) {
        if (logged) log_line("worker", std::string(what) + ": the server answers again");
        return status;
      }
      if (Clock::now() + backoff >= until || (until_stopped && stop_.stopped())) return status;
      if (!logged) {
        log_line("worker", std::string(what) + ": " + describe(status) + "; retrying");
        logged = true;
      }
      if (until_stopped) {
        stop_.sleep_for(backoff);
      } else {
        std::this_thread::sleep_for(backoff);
      }
      backoff = std::min<std::chrono::milliseconds>(backoff * 2, 1000ms);
    }
  }

  grpc::Status lease_run(std::int64_t run_id, Clock::time_point until,
                         v1::LeaseRunResponse* response) {
    v1::LeaseRunRequest request;
    request.set_run_id(run_id);
    *request.mutable_worker() = identity_;
    request.set_lease_ttl_s(options_.lease_ttl_s);
    return with_retry(
        "LeaseRun", until,
        [&](grpc::ClientContext& context) {
          return workers_->LeaseRun(&context, request, response);
        },
        true);
  }

  // One leased run, start to end.
  Outcome execute(const v1::LeaseRunResponse& lease) {
    const std::int64_t run_id = lease.run().id();
    const std::string& lease_id = lease.lease_id();
    const std::string name = "run " + std::to_string(run_id);
    const auto ttl = std::chrono::milliseconds(static_cast<long>(lease.lease_ttl_s() * 1000.0));
    log_line("worker", "leased " + name + " (" + lease.run().case_name() + ", phase " +
                           seconds_text(lease.run().phase_deg()) + "), attempt " +
                           std::to_string(lease.run().attempts()) + ", lease TTL " +
                           seconds_text(lease.lease_ttl_s()) + " s");
    const auto started = Clock::now();

    // Shared with the renewal thread.
    std::mutex mutex;
    std::condition_variable wake;
    bool done = false;
    std::atomic<double> fraction{0.0};
    std::atomic<bool> cancelled{false};
    std::atomic<bool> lost{false};
    std::atomic<bool> unreachable{false};
    std::atomic<bool> refused_token{false};
    std::string lost_reason;
    // The lease is good until about then (as seen from here).
    std::atomic<Clock::time_point> good_until{started + ttl};

    std::thread renewer([&] {
      // Every third of the TTL, and at least every 2 s so that progress stays current.
      const auto interval = std::clamp<std::chrono::milliseconds>(ttl / 3, 100ms, 2000ms);
      std::unique_lock lock(mutex);
      while (!done) {
        if (wake.wait_for(lock, interval, [&] { return done; })) break;
        lock.unlock();
        v1::ReportProgressRequest request;
        request.set_run_id(run_id);
        request.set_lease_id(lease_id);
        request.set_fraction(fraction.load());
        v1::LeaseStatusResponse response;
        const auto sent = Clock::now();
        const grpc::Status status =
            with_retry("ReportProgress", good_until.load(), [&](grpc::ClientContext& context) {
              return workers_->ReportProgress(&context, request, &response);
            });
        lock.lock();
        if (status.ok()) {
          if (response.cancelled()) {
            if (!cancelled.exchange(true)) log_line("worker", name + " was cancelled; stopping");
          } else {
            good_until = sent + ttl;
          }
          continue;
        }
        if (retryable(status)) unreachable = true;
        if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED) refused_token = true;
        if (!lost.exchange(true)) {
          lost_reason = describe(status);
          log_line("worker", name + ": lost the lease (" + lost_reason + "); stopping");
        }
        break;
      }
    });
    const auto stop_renewing = [&] {
      {
        std::lock_guard lock(mutex);
        done = true;
      }
      wake.notify_all();
      if (renewer.joinable()) renewer.join();
    };
    struct Join {
      std::function<void()> stop;
      ~Join() { stop(); }
    } join{stop_renewing};

    RunContext context;
    context.report_progress = [&](double value) {
      if (std::isfinite(value)) fraction = value;
    };
    context.cancelled = [&] { return cancelled || lost || stop_.stopped(); };
    // A worker keeps external solvers' work directories under the system's temporary
    // directory (its runs belong to the server's store, not to this machine).
    context.run_id = run_id;
    RunOutput output;
    std::string error;
    try {
      output = engine_.run(lease.run().spec_json(), context);
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "the engine failed with an exception that is not a std::exception";
    }
    const auto ended = [&]() -> std::optional<Outcome> {
      if (refused_token) return Outcome::kUnauthenticated;
      if (cancelled) return Outcome::kCancelled;
      if (lost) return unreachable ? Outcome::kUnavailable : Outcome::kLost;
      return std::nullopt;
    };
    if (const auto outcome = ended()) return *outcome;
    if (stop_.stopped())
      return fail(run_id, lease_id, "the worker was stopped (SIGTERM/SIGINT)", true,
                  good_until.load());
    if (!error.empty()) {
      log_line("worker", name + " FAILED: " + error);
      return fail(run_id, lease_id, error, false, good_until.load());
    }

    // Upload, then complete; the lease is renewed all along.
    std::int64_t samples = 0;
    for (const auto& channel : output.channels)
      samples += static_cast<std::int64_t>(channel.values.size());
    v1::UploadChannelsResponse uploaded;
    grpc::Status status = grpc::Status::OK;
    if (!output.channels.empty()) {  // a run without channels has nothing to upload
      status =
          with_retry("UploadChannels", good_until.load(), [&](grpc::ClientContext& call_context) {
            return upload(call_context, run_id, lease_id, output, &uploaded);
          });
    }
    if (const auto outcome = ended()) return *outcome;
    if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
        status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
      log_line("worker", name + ": the server refused the channels: " + describe(status));
      return fail(run_id, lease_id,
                  "the server refused the run's channels: " + status.error_message(), false,
                  good_until.load());
    }
    if (!status.ok()) return after_refusal(run_id, lease_id, name, "UploadChannels", status);

    v1::CompleteRunRequest complete;
    complete.set_run_id(run_id);
    complete.set_lease_id(lease_id);
    for (const auto& channel : output.channels) complete.add_channels(channel.name);
    complete.set_engine_version(output.engine_version);
    v1::CompleteRunResponse completed;
    int tries = 0;
    status = with_retry("CompleteRun", good_until.load(), [&](grpc::ClientContext& call_context) {
      ++tries;
      return workers_->CompleteRun(&call_context, complete, &completed);
    });
    if (!status.ok() && tries > 1 && status.error_code() == grpc::StatusCode::FAILED_PRECONDITION &&
        succeeded_under(run_id)) {
      status = grpc::Status::OK;  // an earlier try went through; its answer was lost
    }
    if (!status.ok()) return after_refusal(run_id, lease_id, name, "CompleteRun", status);
    log_line(
        "worker",
        name + " SUCCEEDED: " + std::to_string(output.channels.size()) + " channel(s), " +
            std::to_string(samples) + " samples uploaded, " +
            seconds_text(
                std::round(std::chrono::duration<double>(Clock::now() - started).count() * 10) /
                10) +
            " s");
    return Outcome::kSucceeded;
  }

  grpc::Status upload(grpc::ClientContext& context, std::int64_t run_id,
                      const std::string& lease_id, const RunOutput& output,
                      v1::UploadChannelsResponse* response) {
    auto writer = workers_->UploadChannels(&context, response);
    v1::ChannelUploadChunk chunk;
    chunk.set_run_id(run_id);
    chunk.set_lease_id(lease_id);
    for (const auto& channel : output.channels) {
      const auto total = static_cast<std::int64_t>(channel.values.size());
      chunk.set_channel(channel.name);
      chunk.set_start_time_s(channel.start_time);
      chunk.set_dt_s(channel.dt);
      chunk.set_total_samples(total);
      std::int64_t first = 0;
      do {
        const std::int64_t end = std::min(total, first + kChunkSamples);
        chunk.set_first_index(first);
        chunk.mutable_values()->Clear();
        chunk.mutable_values()->Add(channel.values.begin() + first, channel.values.begin() + end);
        if (!writer->Write(chunk)) return writer->Finish();
        first = end;
      } while (first < total);
    }
    writer->WritesDone();
    return writer->Finish();
  }

  // True when the run is SUCCEEDED under this worker (an answer that was lost in transit).
  bool succeeded_under(std::int64_t run_id) {
    v1::GetRunRequest request;
    request.set_run_id(run_id);
    v1::Run run;
    grpc::ClientContext context;
    prepare(context);
    return runs_->GetRun(&context, request, &run).ok() && run.state() == v1::RUN_STATE_SUCCEEDED &&
           run.worker() == worker_text();
  }

  std::string worker_text() const {
    return identity_.host() + " pid " + std::to_string(identity_.pid());
  }

  // After a refused upload or completion: cancelled, or the lease is gone.
  Outcome after_refusal(std::int64_t run_id, const std::string& lease_id, const std::string& name,
                        const char* what, const grpc::Status& status) {
    if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED) return Outcome::kUnauthenticated;
    if (retryable(status)) {
      log_line("worker", name + ": " + what + ": " + describe(status) +
                             "; giving up (the lease has expired by now)");
      return Outcome::kUnavailable;
    }
    v1::RenewLeaseRequest request;
    request.set_run_id(run_id);
    request.set_lease_id(lease_id);
    v1::LeaseStatusResponse response;
    grpc::ClientContext context;
    prepare(context);
    if (workers_->RenewLease(&context, request, &response).ok() && response.cancelled()) {
      log_line("worker", name + " was cancelled; its result is dropped");
      return Outcome::kCancelled;
    }
    log_line("worker", name + ": " + what + " refused: " + describe(status));
    return Outcome::kLost;
  }

  Outcome fail(std::int64_t run_id, const std::string& lease_id, const std::string& error,
               bool give_back, Clock::time_point until) {
    v1::FailRunRequest request;
    request.set_run_id(run_id);
    request.set_lease_id(lease_id);
    request.set_error(error);
    request.set_give_back(give_back);
    v1::FailRunResponse response;
    const grpc::Status status = with_retry("FailRun", until, [&](grpc::ClientContext& context) {
      return workers_->FailRun(&context, request, &response);
    });
    const std::string name = "run " + std::to_string(run_id);
    if (!status.ok()) return after_refusal(run_id, lease_id, name, "FailRun", status);
    if (give_back) {
      log_line(
          "worker",
          name + " given back (now " +
              std::string(response.run().state() == v1::RUN_STATE_QUEUED ? "QUEUED" : "FAILED") +
              ")");
      return Outcome::kGivenBack;
    }
    return Outcome::kFailed;
  }

  const WorkerOptions& options_;
  RunEngine& engine_;
  StopSignal& stop_;
  std::string token_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::WorkerService::Stub> workers_;
  std::unique_ptr<v1::Runs::Stub> runs_;
  v1::WorkerIdentity identity_;
};

}  // namespace

int run_worker(const WorkerOptions& options, RunEngine& engine) {
  if (options.pull == (options.run_id > 0)) {
    throw std::invalid_argument("run = " + std::to_string(options.run_id) +
                                ": give exactly one of --run ID (ID > 0) and --pull");
  }
  for (const auto& [flag, value] : {std::pair{"lease-ttl-s", options.lease_ttl_s},
                                    std::pair{"idle-exit-s", options.idle_exit_s}}) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      throw std::invalid_argument(std::string(flag) + " = " + seconds_text(value) +
                                  ": must be a finite number of seconds >= 0");
    }
  }
  if (!(options.poll_s > 0.0 && options.poll_s <= 60.0)) {
    throw std::invalid_argument("poll-s = " + seconds_text(options.poll_s) +
                                ": must be in (0, 60] s");
  }
  if (std::getenv("GRPC_VERBOSITY") == nullptr) gpr_set_log_function(quiet_grpc_log);
  // Before any thread starts (gRPC's included), so that every thread inherits the mask.
  StopSignal stop;
  Worker worker(options, engine, stop);
  return options.pull ? worker.pull() : worker.run_one(options.run_id);
}

void register_worker_command(CLI::App& app, WorkerEngineFactory make_engine) {
  auto options = std::make_shared<WorkerOptions>();
  CLI::App* command = app.add_subcommand(
      "worker",
      "Execute a server's runs here: lease one (--run ID) or keep leasing the next QUEUED run "
      "(--pull) over basintwin.v1.WorkerService, run the engine, upload the channels.");
  command->add_option("--server", options->server, "host:port of the server's gRPC endpoint")
      ->required();
  command->add_option("--token-file", options->token_file,
                      "File with the server's bearer token (first line)");
  command->add_option("--tls-ca", options->tls_ca_file,
                      "PEM CA certificates to trust for a TLS server");
  auto* run = command->add_option("--run", options->run_id,
                                  "Execute this run (it must be QUEUED) and exit with a code "
                                  "saying how it ended");
  auto* pull = command->add_flag("--pull", options->pull,
                                 "Keep leasing the next QUEUED run until SIGTERM/SIGINT");
  run->excludes(pull);
  command
      ->add_option("--lease-ttl-s", options->lease_ttl_s,
                   "Lease TTL to ask for [s] (0: the server's default); renewed every third")
      ->capture_default_str();
  command
      ->add_option("--idle-exit-s", options->idle_exit_s,
                   "--pull: exit after this long with nothing to lease [s] (0: never)")
      ->capture_default_str();
  command
      ->add_option("--poll-s", options->poll_s,
                   "--pull: pause between two LeaseRun calls that found nothing [s]")
      ->capture_default_str();
  command->add_option("--call-timeout-s", options->call_timeout_s, "Deadline of one call [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->callback([options, make_engine] {
    const auto engine = make_engine();
    int exit_code = 0;
    try {
      exit_code = run_worker(*options, *engine);
    } catch (const std::invalid_argument& e) {
      log_line("worker", std::string("error: ") + e.what());
      exit_code = code(WorkerExit::kBadOption);
    }
    if (exit_code != 0) throw CLI::RuntimeError(exit_code);
  });
}

}  // namespace basintwin::server
