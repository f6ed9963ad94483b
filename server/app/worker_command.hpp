// `basintwin-server worker`: executes the runs of a remote server (docs/workers.md). It
// leases a run over basintwin.v1.WorkerService, runs the engine on the canonical spec it
// came with (the same RunEngine the server's local executor uses), renews the lease from a
// thread while the engine runs (each renewal carries the progress and tells it when the run
// was cancelled), uploads the channels in chunks and completes the run. Calls that fail
// UNAVAILABLE (a server restarting) are retried with backoff until the lease would have
// expired. Logs go to stderr in the server's style.
//
// --run ID does that run and exits with a code saying how it ended (WorkerExit); --pull
// loops, leasing the next QUEUED run, until SIGTERM or SIGINT (the current run is given
// back to the queue) or until idle for --idle-exit-s.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "server/core/interfaces.hpp"

namespace basintwin::server {

// Exit codes of `worker` (the same numbers as the `basintwin` CLI's where they overlap).
enum class WorkerExit : int {
  kSucceeded = 0,        // --run: the run SUCCEEDED; --pull: stopped by a signal or idle
  kError = 1,            // anything else (a server bug, an unexpected status)
  kBadOption = 3,        // a bad option value (unreadable token file, bad address)
  kNotFound = 4,         // --run: no such run
  kUnavailable = 5,      // the server stayed unreachable until the lease would have expired
  kRunFailed = 6,        // --run: the engine failed; the run is FAILED with its message
  kCancelled = 7,        // --run: a user cancelled the run; the worker stopped
  kLeaseLost = 8,        // --run: the run was not QUEUED, or its lease expired or was refused
  kUnauthenticated = 9,  // the server refused the token
  kGivenBack = 12,       // --run: SIGTERM/SIGINT stopped the run; it was given back to the queue
};

struct WorkerOptions {
  // host:port of the server's gRPC endpoint.
  std::string server;
  // File with the server's bearer token (first line); empty: no token.
  std::filesystem::path token_file;
  // PEM CA certificates to trust for a TLS server; empty: plaintext.
  std::filesystem::path tls_ca_file;
  // --run: the run to execute (> 0); 0 with pull.
  std::int64_t run_id = 0;
  bool pull = false;
  // Lease TTL to ask for [s]; 0: the server's default.
  double lease_ttl_s = 0.0;
  // --pull: exit 0 after this long with nothing to lease [s]; 0: never.
  double idle_exit_s = 0.0;
  // --pull: pause between two LeaseRun calls that found nothing [s].
  double poll_s = 0.5;
  // Deadline of one call [s].
  double call_timeout_s = 10.0;
};

using WorkerEngineFactory = std::function<std::unique_ptr<RunEngine>()>;

// Runs the worker until done; returns the process exit code (WorkerExit).
int run_worker(const WorkerOptions& options, RunEngine& engine);

// Adds `worker` to app, running engines that make_engine makes.
void register_worker_command(CLI::App& app, WorkerEngineFactory make_engine);

}  // namespace basintwin::server
