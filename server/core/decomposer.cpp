#include "server/core/decomposer.hpp"

#include <chrono>
#include <string>
#include <vector>

#include "server/common/log.hpp"

namespace basintwin::server {

void Decomposer::start() {
  // A PENDING decomposition was being computed when the process died (its parts and summary
  // are written in one transaction with its completion, so nothing of it is stored): drop
  // the claim and compute it again, with every group that completed without one.
  const int discarded = store_.discard_pending_decompositions();
  if (discarded > 0) {
    log_line("core", std::to_string(discarded) + " interrupted decomposition(s) recomputed");
  }
  pool_.start();
}

void Decomposer::schedule_unfinished() {
  for (std::int64_t after = 0;;) {
    const auto batches = store_.list_batches({.state = RunState::kRunning}, after, 200);
    if (batches.empty()) break;
    for (const auto& batch : batches) {
      after = batch.id;
      schedule_batch(batch);
    }
  }
}

void Decomposer::schedule(std::int64_t batch_id, int group_index) {
  pool_.post([this, batch_id, group_index] { decompose_if_complete(batch_id, group_index); });
}

void Decomposer::schedule_batch(const BatchRecord& batch) {
  if (batch.kind == BatchKind::kSingle) return;
  for (int group = 0; group < batch.group_count; ++group) schedule(batch.id, group);
}

void Decomposer::decompose_if_complete(std::int64_t batch_id, int group_index) {
  const auto batch = store_.get_batch(batch_id);
  if (!batch || batch->kind == BatchKind::kSingle) return;
  std::vector<RunRecord> members;
  for (auto& run : store_.group_runs(batch_id, group_index)) {
    if (run.state == RunState::kSucceeded) members.push_back(std::move(run));
  }
  std::vector<double> phases;
  for (const auto& run : members) phases.push_back(run.phase_deg);
  if (phases != batch->phases_deg) return;  // not complete (yet)
  std::vector<std::int64_t> ids;
  for (const auto& run : members) ids.push_back(run.id);
  // Exactly one caller wins the claim; the others see the group as taken.
  if (!store_.claim_decomposition(batch_id, group_index, ids, phases)) return;

  const std::string where =
      "batch " + std::to_string(batch_id) + " group " + std::to_string(group_index);
  try {
    using Clock = std::chrono::steady_clock;
    const auto ms_since = [](Clock::time_point from) {
      return std::to_string(
          std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - from).count());
    };
    const auto read_start = Clock::now();
    std::vector<PhaseMember> inputs;
    for (const auto& run : members) {
      PhaseMember member{run.id, run.phase_deg, run.source, run.spec_json, {}};
      const ChannelOwner owner{ChannelOwnerKind::kRun, run.reused_from.value_or(run.id)};
      for (const auto& info : store_.list_channels(owner)) {
        if (auto channel = store_.read_channel(owner, info.name)) {
          member.channels.push_back(std::move(*channel));
        }
      }
      inputs.push_back(std::move(member));
    }
    const std::string read_ms = ms_since(read_start);
    const auto analysis_start = Clock::now();
    DecompositionOutput output = analyzer_.analyze(inputs);
    const std::string analysis_ms = ms_since(analysis_start);
    const auto store_start = Clock::now();
    store_.complete_decomposition(batch_id, group_index, output.parts, output.summary_json,
                                  analyzer_.version());
    log_line("core", "decomposed " + where + " (" + std::to_string(output.parts.size()) +
                         " parts; members read in " + read_ms + " ms, analysed in " + analysis_ms +
                         " ms, stored in " + ms_since(store_start) + " ms)");
  } catch (const std::exception& e) {
    log_line("core", "decomposition of " + where + " FAILED: " + e.what());
    store_.fail_decomposition(batch_id, group_index, e.what());
  }
  publisher_.publish_batch(batch_id);
}

}  // namespace basintwin::server
