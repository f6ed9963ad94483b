// `basintwin-server serve`: the long-running service. It opens the data directory, starts
// the executor and the gRPC server, logs readable lines on stderr, and drains on SIGINT or
// SIGTERM: stop accepting calls, give running runs a grace period, requeue the rest,
// exit 0.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "server/core/calibrations.hpp"
#include "server/core/interfaces.hpp"
#include "server/core/run_executor.hpp"
#include "server/grpc/catalog_service.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

struct ServeOptions {
  std::filesystem::path data_dir;
  std::string grpc_listen = "127.0.0.1:50051";
  // host:port of the HTTP/JSON gateway (server/http); empty: no HTTP server.
  std::string http_listen;
  // The dashboard's built files, served by the HTTP gateway when the directory exists.
  std::filesystem::path http_static_dir = "web-dashboard/dist";
  int workers = 2;
  // Read-only SQLite connections for fetches (StoreOptions::read_connections; 0: reads share
  // the writer's connection and wait for its write transactions).
  int read_connections = 2;
  // Floater definitions cases and calibrations may name by id (every DIR/*.json); empty:
  // none. Fitted floaters are saved in DATA_DIR/floaters either way.
  std::filesystem::path floaters_dir;
  // Engine threads of one calibration at most; 0: the --workers count.
  int calibration_threads = 0;
  // Wall-time limit of one calibration [s]; 0: none.
  double calibration_time_limit_s = 0.0;
  // File holding the bearer token (first line, surrounding whitespace ignored).
  std::filesystem::path auth_token_file;
  // PEM certificate (chain) and private key for TLS on gRPC; both or neither.
  std::filesystem::path tls_cert_file;
  std::filesystem::path tls_key_file;
  // Seconds running runs get to finish on SIGINT/SIGTERM before they are requeued.
  double grace_s = 10.0;
  // Wall-time limit of one run [s]; 0: none.
  double run_time_limit_s = 0.0;
  std::int64_t max_queued_runs = 10000;
  std::int64_t max_upload_samples = std::int64_t{1} << 25;
  // Admission budget of one run (ServiceOptions::max_run_samples, max_run_bytes).
  std::int64_t max_run_samples = 50'000'000;
  double max_run_bytes = 2e9;
  // The run backend: "local" (this process's pool of `workers` threads), "workers"
  // (remote `worker --pull` processes lease the runs) or "slurm" (one Slurm job per run).
  std::string executor = "local";
  // Worker leases: the TTL a worker gets when it asks for none [s], and how many times a run
  // is started before an expired lease makes it FAILED.
  double lease_ttl_s = 30.0;
  int max_attempts = 3;
  // --- Options of the slurm backend (docs/slurm.md), set by its --slurm-* flags.
  // Partition every job goes to (required with --executor slurm).
  std::string slurm_partition;
  // sbatch --account, when not empty.
  std::string slurm_account;
  // sbatch --time in Slurm's syntax; empty: the partition's default.
  std::string slurm_time;
  // CPUs per job, in [1, the partition's largest node].
  int slurm_cpus = 1;
  // The address the compute nodes dial; empty: the gRPC listen address (bound port).
  std::string slurm_worker_server;
  // CA file the workers trust with TLS; empty: --tls-cert-file's certificate.
  std::filesystem::path slurm_worker_tls_ca;
};

// The run backend `options.executor` names, over the service's store and engine. This is
// where backends plug in: `local` and `workers` are built here; `slurm` is made by the
// Slurm backend's factory (server/executor/slurm_*). server_address is the gRPC address
// workers started by a backend dial back to ("127.0.0.1:50051"; the bound port, so port 0
// works). Throws std::invalid_argument naming the option for an unknown backend.
std::unique_ptr<RunExecutor> make_run_executor(const ServeOptions& options,
                                               const std::string& server_address, Store& store,
                                               RunEngine& engine,
                                               RunExecutor::RunListener listener);

using EngineFactory = std::function<std::unique_ptr<RunEngine>()>;
using AnalyzerFactory = std::function<std::unique_ptr<PairAnalyzer>()>;
using CatalogFactory = std::function<std::unique_ptr<CatalogSource>()>;
using SeriesAnalyzerFactory = std::function<std::unique_ptr<SeriesAnalyzer>()>;
// The calibration engine over the floaters of floaters_dir (empty: none) and the folder where
// fitted floaters are saved (DATA_DIR/floaters).
using CalibrationEngineFactory = std::function<std::unique_ptr<CalibrationEngine>(
    const std::filesystem::path& floaters_dir, const std::filesystem::path& saved_dir)>;

// Runs the service until SIGINT or SIGTERM. Returns the process exit code. With a catalog
// the CaseCatalog service (and /api/v1/cases) is served too; with a series analyzer the
// spectra.
// With a calibration engine, calibrations are served too (basintwin.v1.Calibrations,
// /api/v1/calibrations) and cases may name its floaters.
int run_serve(const ServeOptions& options, RunEngine& engine, PairAnalyzer& analyzer,
              const CatalogSource* catalog = nullptr, const SeriesAnalyzer* series = nullptr,
              CalibrationEngine* calibration = nullptr);

// Adds `serve` to app; the factories give the engine, analyzer and (optional) catalogue
// and series analyzer the service runs.
void register_serve_command(CLI::App& app, EngineFactory make_engine, AnalyzerFactory make_analyzer,
                            CatalogFactory make_catalog = {},
                            SeriesAnalyzerFactory make_series = {},
                            CalibrationEngineFactory make_calibration = {});

}  // namespace basintwin::server
