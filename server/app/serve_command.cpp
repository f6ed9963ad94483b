#include "server/app/serve_command.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/common/log.hpp"
#include "server/core/service.hpp"
#include "server/executor/executor.hpp"
#include "server/executor/workers_executor.hpp"
#include "server/grpc/grpc_server.hpp"
#include "server/http/http_server.hpp"
#include "server/net/bearer.hpp"
#include "server/net/listen_address.hpp"
#include "server/slurm/slurm_executor.hpp"

namespace basintwin::server {

namespace {

ExecutorOptions local_executor_options(const ServeOptions& options) {
  ExecutorOptions executor;
  executor.workers = options.workers;
  executor.run_time_limit =
      std::chrono::milliseconds(static_cast<long>(options.run_time_limit_s * 1000.0));
  executor.work_root = std::filesystem::absolute(options.data_dir) / "cfd";
  return executor;
}

// The Slurm backend's options from serve's: the worker is this executable, with the
// server's token file and (with TLS) a CA to trust; a wildcard listen host is replaced by this
// host's name, which the compute nodes can resolve (0.0.0.0 is no address to dial).
slurm::SlurmExecutorOptions slurm_executor_options(const ServeOptions& options,
                                                   const std::string& server_address) {
  slurm::SlurmExecutorOptions slurm;
  slurm.partition = options.slurm_partition;
  slurm.account = options.slurm_account;
  slurm.time_limit = options.slurm_time;
  slurm.cpus = options.slurm_cpus;
  slurm.worker_server = options.slurm_worker_server;
  if (slurm.worker_server.empty()) {
    const auto colon = server_address.rfind(':');
    std::string host = server_address.substr(0, colon);
    if (host == "0.0.0.0" || host == "[::]" || host == "::" || host.empty()) {
      char name[256] = {};
      if (::gethostname(name, sizeof name - 1) == 0) host = name;
    }
    slurm.worker_server = host + server_address.substr(colon);
  }
  slurm.worker_binary = std::filesystem::read_symlink("/proc/self/exe");
  if (!options.auth_token_file.empty()) {
    slurm.worker_token_file = std::filesystem::absolute(options.auth_token_file);
  }
  if (!options.slurm_worker_tls_ca.empty()) {
    slurm.worker_tls_ca_file = std::filesystem::absolute(options.slurm_worker_tls_ca);
  } else if (!options.tls_cert_file.empty()) {
    slurm.worker_tls_ca_file = std::filesystem::absolute(options.tls_cert_file);
  }
  slurm.data_dir = std::filesystem::absolute(options.data_dir);
  // A tank run (solver.kind "openfoam", docs/cfd.md) with ranks > 1 is one job of that many
  // tasks. The run's canonical spec holds the whole solver object (its reuse key does).
  slurm.tasks_of_run = [](const RunRecord& run) {
    const auto doc = nlohmann::json::parse(run.spec_json, nullptr, false);
    if (!doc.is_object() || !doc.contains("solver")) return 1;
    const auto& solver = doc["solver"];
    if (!solver.is_object() || solver.value("kind", std::string("engine")) != "openfoam") return 1;
    const auto ranks = solver.find("ranks");
    return ranks != solver.end() && ranks->is_number_integer() ? ranks->get<int>() : 1;
  };
  return slurm;
}

// The catalogue as the transports see it on a server that knows floaters beyond the built-ins:
// a case naming one (serve --floaters, a fitted floater) is validated with the definition
// inline, as ServiceCore inlines it into a submission.
class FloaterAwareCatalog final : public CatalogSource {
 public:
  FloaterAwareCatalog(const CatalogSource& inner, const CalibrationEngine& floaters)
      : inner_(inner), floaters_(floaters) {}
  std::vector<CaseSummary> list() const override { return inner_.list(); }
  std::optional<CatalogCase> get(const std::string& name) const override {
    return inner_.get(name);
  }
  std::string names() const override { return inner_.names(); }
  ValidatedCase validate(const std::string& spec_json) const override {
    auto spec = nlohmann::json::parse(spec_json, nullptr, false);
    if (spec.is_object() && spec.contains("floater") && spec["floater"].is_string()) {
      if (const auto definition =
              floaters_.floater_definition(spec["floater"].get<std::string>())) {
        spec["floater"] = nlohmann::json::parse(*definition);
        return inner_.validate(spec.dump());
      }
    }
    return inner_.validate(spec_json);
  }

 private:
  const CatalogSource& inner_;
  const CalibrationEngine& floaters_;
};

}  // namespace

std::unique_ptr<RunExecutor> make_run_executor(const ServeOptions& options,
                                               const std::string& server_address, Store& store,
                                               RunEngine& engine,
                                               RunExecutor::RunListener listener) {
  if (options.executor == "local") {
    return std::make_unique<LocalRunExecutor>(store, engine, local_executor_options(options),
                                              std::move(listener));
  }
  if (options.executor == "workers") {
    return std::make_unique<WorkersRunExecutor>(store, std::move(listener));
  }
  if (options.executor == "slurm") {
    return std::make_unique<slurm::SlurmExecutor>(
        store, slurm_executor_options(options, server_address), std::move(listener));
  }
  throw std::invalid_argument("executor = " + options.executor +
                              ": allowed local (default), workers or slurm");
}

int run_serve(const ServeOptions& options, RunEngine& engine, PairAnalyzer& analyzer,
              const CatalogSource* catalog, const SeriesAnalyzer* series,
              CalibrationEngine* calibration) {
  if (!(options.run_time_limit_s >= 0.0) || !std::isfinite(options.run_time_limit_s)) {
    throw std::invalid_argument("run-time-limit = " + std::to_string(options.run_time_limit_s) +
                                ": must be >= 0 s (0: no limit)");
  }
  if (!(options.grace_s >= 0.0) || !std::isfinite(options.grace_s)) {
    throw std::invalid_argument("grace = " + std::to_string(options.grace_s) + ": must be >= 0 s");
  }
  // Block the drain signals in every thread (threads inherit the mask), and wait for them
  // here: no async-signal-safety concerns, and the drain runs on an ordinary thread.
  sigset_t drain_signals;
  sigemptyset(&drain_signals);
  sigaddset(&drain_signals, SIGINT);
  sigaddset(&drain_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &drain_signals, nullptr);

  if (!(options.lease_ttl_s >= 1.0 && options.lease_ttl_s <= 3600.0)) {
    throw std::invalid_argument("lease-ttl = " + std::to_string(options.lease_ttl_s) +
                                ": must be in [1, 3600] s");
  }
  if (options.max_attempts < 1) {
    throw std::invalid_argument("max-attempts = " + std::to_string(options.max_attempts) +
                                ": must be >= 1");
  }
  if (options.executor != "local" && options.executor != "workers" && options.executor != "slurm") {
    throw std::invalid_argument("executor = " + options.executor +
                                ": allowed local (default), workers or slurm");
  }
  // The local backend's options are checked before the data directory is touched.
  if (options.executor == "local") validate(local_executor_options(options));
  ServiceOptions service_options;
  service_options.store.read_connections = options.read_connections;
  service_options.lease.default_ttl =
      std::chrono::milliseconds(static_cast<long>(options.lease_ttl_s * 1000.0));
  service_options.lease.max_attempts = options.max_attempts;
  service_options.max_queued_runs = options.max_queued_runs;
  service_options.max_upload_samples = options.max_upload_samples;
  service_options.max_run_samples = options.max_run_samples;
  service_options.max_run_bytes = options.max_run_bytes;
  GrpcServerOptions grpc_options;
  grpc_options.listen = options.grpc_listen;
  std::unique_ptr<FloaterAwareCatalog> floater_aware_catalog;
  if (catalog != nullptr && calibration != nullptr) {
    floater_aware_catalog = std::make_unique<FloaterAwareCatalog>(*catalog, *calibration);
    catalog = floater_aware_catalog.get();
  }
  grpc_options.catalog = catalog;
  if (!options.auth_token_file.empty())
    grpc_options.auth_token = read_bearer_token_file(options.auth_token_file, "auth-token-file");
  if (options.tls_cert_file.empty() != options.tls_key_file.empty()) {
    throw std::invalid_argument(
        options.tls_cert_file.empty()
            ? "tls-cert = (missing): --tls-key " + options.tls_key_file.string() +
                  " needs --tls-cert FILE too (both or neither)"
            : "tls-key = (missing): --tls-cert " + options.tls_cert_file.string() +
                  " needs --tls-key FILE too (both or neither)");
  }
  if (!options.tls_cert_file.empty()) {
    grpc_options.tls = load_tls_files(options.tls_cert_file, options.tls_key_file);
  }
  // Refuse a non-loopback address without a token before touching the data directory.
  if (!grpc_options.auth_token && !is_loopback_listen_address(grpc_options.listen)) {
    throw std::invalid_argument("grpc-listen = " + grpc_options.listen +
                                ": listening beyond loopback needs --auth-token-file");
  }
  if (!options.http_listen.empty() && !grpc_options.auth_token &&
      !is_loopback_listen_address(options.http_listen)) {
    throw std::invalid_argument("http-listen = " + options.http_listen +
                                ": listening beyond loopback needs --auth-token-file");
  }

  // The backend is made in core.start(), once the gRPC server is bound, so that a backend
  // starting workers can tell them the bound port. Calls arriving in between are stored and
  // found by start() (ServiceCore::start).
  std::string server_address;
  ServiceCore core(
      options.data_dir, engine, analyzer,
      [&options, &server_address](Store& store, RunEngine& run_engine,
                                  RunExecutor::RunListener listener) {
        return make_run_executor(options, server_address, store, run_engine, std::move(listener));
      },
      service_options, series);
  std::unique_ptr<Calibrations> calibrations;
  if (calibration != nullptr) {
    core.set_floater_lookup(
        [calibration](const std::string& id) { return calibration->floater_definition(id); });
    CalibrationOptions calibration_options;
    calibration_options.threads =
        options.calibration_threads > 0 ? options.calibration_threads : options.workers;
    calibration_options.time_limit_s = options.calibration_time_limit_s;
    calibration_options.max_attempts = options.max_attempts;
    calibrations = std::make_unique<Calibrations>(core, *calibration, calibration_options);
    grpc_options.calibrations = calibrations.get();
  }
  GrpcServer server(core, grpc_options);
  server_address = grpc_options.listen.substr(0, grpc_options.listen.rfind(':')) + ":" +
                   std::to_string(server.port());
  log_line("serve", "listening on " +
                        grpc_options.listen.substr(0, grpc_options.listen.rfind(':')) + ":" +
                        std::to_string(server.port()) + (grpc_options.tls ? " (TLS)" : "") +
                        (grpc_options.auth_token ? " (token required)" : ""));
  log_line("serve", "data directory " + options.data_dir.string() + ", executor " +
                        options.executor +
                        (options.executor == "local"
                             ? " (" + std::to_string(options.workers) + " worker thread(s))"
                             : std::string()) +
                        ", engine " + engine.version());
  core.start();
  if (calibrations) calibrations->start();
  std::unique_ptr<HttpServer> http_server;
  if (!options.http_listen.empty()) {
    http_server =
        std::make_unique<HttpServer>(core, HttpServerOptions{.listen = options.http_listen,
                                                             .auth_token = grpc_options.auth_token,
                                                             .static_dir = options.http_static_dir,
                                                             .catalog = catalog,
                                                             .tls = grpc_options.tls,
                                                             .calibrations = calibrations.get()});
    log_line("serve", std::string(grpc_options.tls ? "HTTPS" : "HTTP") + " gateway on " +
                          options.http_listen.substr(0, options.http_listen.rfind(':')) + ":" +
                          std::to_string(http_server->port()));
  }

  int signal_number = 0;
  sigwait(&drain_signals, &signal_number);
  const auto grace = std::chrono::milliseconds(static_cast<long>(options.grace_s * 1000.0));
  log_line("serve", std::string(signal_number == SIGINT ? "SIGINT" : "SIGTERM") +
                        ": draining (grace " + std::to_string(grace.count()) + " ms)");
  if (http_server) http_server->shutdown();
  server.shutdown(std::chrono::milliseconds(std::min<long>(grace.count(), 2000)));
  if (calibrations) calibrations->shutdown();
  core.shutdown(grace);
  log_line("serve", "stopped");
  return 0;
}

void register_serve_command(CLI::App& app, EngineFactory make_engine, AnalyzerFactory make_analyzer,
                            CatalogFactory make_catalog, SeriesAnalyzerFactory make_series,
                            CalibrationEngineFactory make_calibration) {
  auto options = std::make_shared<ServeOptions>();
  CLI::App* serve = app.add_subcommand(
      "serve", "Run the service: durable queue, SQLite store and gRPC API (loopback by default).");
  serve->add_option("--data-dir", options->data_dir, "Directory of the database (created)")
      ->required();
  serve->add_option("--grpc-listen", options->grpc_listen, "host:port for gRPC (port 0: any)")
      ->capture_default_str();
  serve->add_option("--http-listen", options->http_listen,
                    "host:port for the HTTP/JSON gateway and events, e.g. 127.0.0.1:8080 "
                    "(port 0: any; default: no HTTP)");
  serve
      ->add_option("--http-static-dir", options->http_static_dir,
                   "Dashboard files the HTTP gateway serves under / when the directory exists")
      ->capture_default_str();
  serve->add_option("--workers", options->workers, "Engine worker threads (--executor local)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  serve
      ->add_option("--read-connections", options->read_connections,
                   "Read-only database connections for fetches, so that reads do not wait for "
                   "a write transaction (0: reads share the writer's connection)")
      ->check(CLI::Range(0, kMaxReadConnections))
      ->capture_default_str();
  serve
      ->add_option("--executor", options->executor,
                   "Run backend: local (this process runs the engine), workers (`worker "
                   "--pull` processes lease the runs) or slurm (one Slurm job per run)")
      ->check(CLI::IsMember({"local", "workers", "slurm"}))
      ->capture_default_str();
  // The backend's own options: refused unless --executor slurm (checked in the callback).
  const std::vector<CLI::Option*> slurm_options{
      serve->add_option("--slurm-partition", options->slurm_partition,
                        "--executor slurm: the partition every job goes to (docs/slurm.md)"),
      serve->add_option("--slurm-account", options->slurm_account,
                        "--executor slurm: sbatch --account of every job"),
      serve->add_option(
          "--slurm-time", options->slurm_time,
          "--executor slurm: sbatch --time of every job (Slurm's syntax, e.g. 2:00:00)"),
      serve
          ->add_option("--slurm-cpus", options->slurm_cpus,
                       "--executor slurm: CPUs per job, 1 to the partition's largest node")
          ->capture_default_str(),
      serve->add_option("--slurm-worker-server", options->slurm_worker_server,
                        "--executor slurm: host:port the compute nodes dial (default: the "
                        "gRPC listen address)"),
      serve->add_option("--slurm-worker-tls-ca", options->slurm_worker_tls_ca,
                        "--executor slurm: CA file the workers trust (default: --tls-cert)")};
  serve
      ->add_option("--lease-ttl", options->lease_ttl_s,
                   "Lease TTL a worker gets when it asks for none [s], in [1, 3600]")
      ->capture_default_str();
  serve
      ->add_option("--max-attempts", options->max_attempts,
                   "Times a run is started before an expired lease makes it FAILED")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve->add_option("--floaters", options->floaters_dir,
                    "Folder of floater definitions (every DIR/*.json, registered by its id) that "
                    "cases and calibrations may name; fitted floaters are saved in "
                    "DATA_DIR/floaters");
  serve
      ->add_option("--calibration-threads", options->calibration_threads,
                   "Engine threads of one calibration at most (0: the --workers count); "
                   "calibrations run one at a time beside the runs")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  serve
      ->add_option("--calibration-time-limit", options->calibration_time_limit_s,
                   "Wall-time limit of one calibration [s]; a fit past it is stopped and "
                   "stored FAILED (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  serve->add_option("--auth-token-file", options->auth_token_file,
                    "File with the bearer token every call must present; required to listen "
                    "beyond loopback");
  serve->add_option("--tls-cert", options->tls_cert_file,
                    "PEM certificate (chain) for TLS on gRPC; needs --tls-key");
  serve->add_option("--tls-key", options->tls_key_file,
                    "Unencrypted PEM private key of --tls-cert");
  serve
      ->add_option("--grace", options->grace_s,
                   "Seconds running runs get to finish on SIGINT/SIGTERM [s]")
      ->capture_default_str();
  serve
      ->add_option("--run-time-limit", options->run_time_limit_s,
                   "Wall-time limit of one run [s]; a run past it is stopped and stored "
                   "FAILED (0: no limit)")
      ->capture_default_str();
  serve
      ->add_option("--max-queued-runs", options->max_queued_runs,
                   "Queue limit; submissions past it get RESOURCE_EXHAUSTED")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve
      ->add_option("--max-upload-samples", options->max_upload_samples,
                   "Largest measured upload in samples (8 bytes each)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve
      ->add_option("--max-run-samples", options->max_run_samples,
                   "Largest run queued, in output samples over all channels (estimated from "
                   "the spec: duration x output rate x channels); larger runs are refused "
                   "naming the fields to change")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve
      ->add_option("--max-run-bytes", options->max_run_bytes,
                   "Largest run queued, in estimated peak memory [B] (output and wave field; "
                   "docs/server.md, Admission)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve->callback([options, slurm_options, make_engine, make_analyzer, make_catalog, make_series,
                   make_calibration] {
    if (options->executor != "slurm") {
      for (const CLI::Option* option : slurm_options) {
        if (option->count() == 0) continue;
        throw std::invalid_argument(option->get_name() + " = " + option->as<std::string>() +
                                    ": only with --executor slurm (this server's executor is " +
                                    options->executor + ")");
      }
    }
    const auto engine = make_engine();
    const auto analyzer = make_analyzer();
    const auto catalog = make_catalog ? make_catalog() : nullptr;
    const auto series = make_series ? make_series() : nullptr;
    if (!make_calibration && !options->floaters_dir.empty()) {
      throw std::invalid_argument("floaters = " + options->floaters_dir.string() +
                                  ": this server has no calibration engine to read them");
    }
    const auto calibration =
        make_calibration ? make_calibration(options->floaters_dir, options->data_dir / "floaters")
                         : nullptr;
    const int code =
        run_serve(*options, *engine, *analyzer, catalog.get(), series.get(), calibration.get());
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace basintwin::server
