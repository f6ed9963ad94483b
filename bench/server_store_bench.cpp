// The server's SQLite store on a real file (WAL, synchronous=FULL): the cost of the
// operations a run goes through. A "run" is 30 channels of 60 s at 200 Hz (12001 samples
// each, 2.9 MB of float64), the size of a full floater run.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "server/storage/store.hpp"

namespace bs = basintwin::server;

namespace {

constexpr int kChannels = 30;
constexpr std::size_t kSamples = 12001;

std::vector<bs::Channel> run_channels() {
  std::vector<bs::Channel> channels;
  for (int c = 0; c < kChannels; ++c) {
    bs::Channel channel{"channel." + std::to_string(c), 0.0, 0.005, {}};
    channel.values.resize(kSamples);
    for (std::size_t i = 0; i < kSamples; ++i) channel.values[i] = std::sin(0.001 * i + c);
    channels.push_back(std::move(channel));
  }
  return channels;
}

std::filesystem::path fresh_dir(const char* name) {
  auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

bs::NewRun new_run(int i) {
  bs::NewRun run;
  run.case_name = "F11";
  run.spec_json = "{\"i\":" + std::to_string(i) + "}";
  run.spec_hash = run.spec_json;
  run.engine_version = "bench";
  return run;
}

// One acknowledged submission: a pair batch with two runs, committed with fsync.
void BM_SubmitPair(benchmark::State& state) {
  bs::Store store(fresh_dir("basintwin-bench-submit"));
  bs::NewBatch batch{bs::BatchKind::kPair, "", {0, 180}, 1, "{}"};
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(store.create_batch(batch, {new_run(i), new_run(i + 1)}, 1000000));
    i += 2;
  }
}
BENCHMARK(BM_SubmitPair)->Unit(benchmark::kMillisecond);

// Completing a run: its 30 channels written in one transaction.
void BM_CompleteRun30Channels(benchmark::State& state) {
  bs::Store store(fresh_dir("basintwin-bench-complete"));
  const auto channels = run_channels();
  bs::NewBatch batch{bs::BatchKind::kSingle, "", {0}, 1, "{}"};
  int i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto id = store.create_batch(batch, {new_run(i++)})->run_ids.at(0);
    store.mark_running(id);
    state.ResumeTiming();
    store.complete_run(id, channels, "");
  }
  state.SetBytesProcessed(state.iterations() * kChannels * kSamples * 8);
}
BENCHMARK(BM_CompleteRun30Channels)->Unit(benchmark::kMillisecond);

// Reading every channel of a run back, checksums verified.
void BM_ReadRun30Channels(benchmark::State& state) {
  bs::Store store(fresh_dir("basintwin-bench-read"));
  const auto id =
      store.create_batch({bs::BatchKind::kSingle, "", {0}, 1, "{}"}, {new_run(0)})->run_ids.at(0);
  store.mark_running(id);
  store.complete_run(id, run_channels(), "");
  for (auto _ : state) {
    for (int c = 0; c < kChannels; ++c) {
      benchmark::DoNotOptimize(
          store.read_channel({bs::ChannelOwnerKind::kRun, id}, "channel." + std::to_string(c)));
    }
  }
  state.SetBytesProcessed(state.iterations() * kChannels * kSamples * 8);
}
BENCHMARK(BM_ReadRun30Channels)->Unit(benchmark::kMillisecond);

// A throttled progress write (one fsync'd UPDATE).
void BM_ProgressUpdate(benchmark::State& state) {
  bs::Store store(fresh_dir("basintwin-bench-progress"));
  const auto id =
      store.create_batch({bs::BatchKind::kSingle, "", {0}, 1, "{}"}, {new_run(0)})->run_ids.at(0);
  store.mark_running(id);
  double fraction = 0.0;
  for (auto _ : state) {
    fraction = std::fmod(fraction + 0.01, 1.0);
    store.update_progress(id, fraction);
  }
}
BENCHMARK(BM_ProgressUpdate)->Unit(benchmark::kMicrosecond);

}  // namespace
