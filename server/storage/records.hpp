// What the store keeps, as plain values: runs, batches, channel descriptions and
// decompositions, with the state enums and their stored spellings.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace basintwin::server {

// Life cycle of a run (docs/server.md). QUEUED and RUNNING are active; the others are
// terminal and never change again.
enum class RunState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };
// SIMULATED: produced by the engine from its spec. MEASURED: uploaded by a user.
enum class RunSource { kSimulated, kMeasured };
// single: one run. pair: groups of phase twins [0, 180]. four_phase: groups [0, 90, 180,
// 270]. sweep: one group (a pair or a four-phase set) per swept combination.
enum class BatchKind { kSingle, kPair, kFourPhase, kSweep };
// A group's decomposition: claimed (PENDING) by the worker computing it, then SUCCEEDED or
// FAILED.
enum class DecompositionState { kPending, kSucceeded, kFailed };

// Stored spellings: "QUEUED", "SIMULATED", "four_phase", "PENDING", ...
std::string_view to_string(RunState state);
std::string_view to_string(RunSource source);
std::string_view to_string(BatchKind kind);
std::string_view to_string(DecompositionState state);
// Parsing the stored spellings; std::nullopt for anything else.
std::optional<RunState> parse_run_state(std::string_view text);
std::optional<RunSource> parse_run_source(std::string_view text);
std::optional<BatchKind> parse_batch_kind(std::string_view text);
std::optional<DecompositionState> parse_decomposition_state(std::string_view text);

bool is_terminal(RunState state);

// Timestamps are Unix time in milliseconds (UTC).
using TimestampMs = std::int64_t;
TimestampMs now_ms();

struct RunRecord {
  std::int64_t id = 0;
  std::int64_t batch_id = 0;
  // Index of the run's group (a pair or a four-phase set) within its batch, from 0.
  int group_index = 0;
  std::string case_name;
  // Phase shift psi [deg] in [0, 360).
  double phase_deg = 0.0;
  RunSource source = RunSource::kSimulated;
  // The canonical spec (sorted keys, no whitespace) and its SHA-256 in hex.
  std::string spec_json;
  std::string spec_hash;
  std::string engine_version;
  RunState state = RunState::kQueued;
  // Fraction of simulated time done, in [0, 1].
  double progress = 0.0;
  // Why the run FAILED (empty otherwise).
  std::string error;
  TimestampMs created_at = 0;
  std::optional<TimestampMs> started_at;
  std::optional<TimestampMs> finished_at;
  // Set when the run was answered from an earlier run's stored result (result reuse): its
  // channels are that run's.
  std::optional<std::int64_t> reused_from;
  // How many times the run was started (by the local executor or under a worker lease).
  int attempts = 0;
  // The run's current (or last) worker lease: its id, empty when it never had one; the
  // worker's self-description ("host pid 1234"); when it expires [Unix ms] unless renewed.
  std::string lease_id;
  std::string lease_worker;
  std::optional<TimestampMs> lease_expires_at;
  // The run backend's id for it (a Slurm job id), empty when none.
  std::string executor_job;
  // How many times the run's stored row was written: 1 when inserted, and every change adds
  // 1. Of two records of one run, the one with the larger version is the newer.
  std::int64_t version = 0;
};

struct BatchRecord {
  std::int64_t id = 0;
  BatchKind kind = BatchKind::kSingle;
  std::string label;
  // Phase shifts of every group [deg], e.g. [0, 180] for pairs.
  std::vector<double> phases_deg;
  int group_count = 0;
  // The submission that made the batch, as JSON (kept for the record).
  std::string request_json;
  RunState state = RunState::kQueued;
  // Mean progress over the expected members (group_count * phases), in [0, 1].
  double progress = 0.0;
  TimestampMs created_at = 0;
  std::optional<TimestampMs> finished_at;
  // Member run ids in (group, phase) order; missing uploads are absent.
  std::vector<std::int64_t> run_ids;
};

// Who a stored channel belongs to: a run's output or a decomposition's parts.
enum class ChannelOwnerKind { kRun, kDecomposition };
struct ChannelOwner {
  ChannelOwnerKind kind = ChannelOwnerKind::kRun;
  std::int64_t id = 0;
};

// A stored channel without its samples.
struct ChannelInfo {
  std::int64_t id = 0;
  std::string name;
  double start_time = 0.0;
  double dt = 0.0;
  std::int64_t sample_count = 0;
  int chunk_count = 0;
  // ChannelChecksum of the samples (16 hex digits).
  std::string checksum;
};

struct DecompositionRecord {
  std::int64_t id = 0;
  std::int64_t batch_id = 0;
  int group_index = 0;
  DecompositionState state = DecompositionState::kPending;
  // Member runs in phase order.
  std::vector<std::int64_t> run_ids;
  std::vector<double> phases_deg;
  std::string analyzer_version;
  // Summary metrics as JSON (the analyzer's choice of keys).
  std::string summary_json;
  std::string error;
  TimestampMs created_at = 0;
  std::optional<TimestampMs> finished_at;
};

}  // namespace basintwin::server
