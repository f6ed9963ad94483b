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

// Listings at scale: 5,000 runs (500 sweep batches of 10), the newest 50 as the dashboard's
// first page. Newest first on the server reads 51 rows from the end of the id index; before
// it, a client listed every run oldest first (5 pages of 1,000) and kept the last 50.
bs::Store& store_of_5000_runs() {
  static bs::Store* store = [] {
    auto* s = new bs::Store(fresh_dir("basintwin-bench-list"));
    int i = 0;
    for (int b = 0; b < 500; ++b) {
      std::vector<bs::NewRun> runs;
      for (int r = 0; r < 10; ++r) runs.push_back(new_run(i++));
      s->create_batch({bs::BatchKind::kSweep, "", {0}, 10, "{}"}, runs, 1000000);
    }
    return s;
  }();
  return *store;
}

void BM_ListNewest50Of5000(benchmark::State& state) {
  bs::Store& store = store_of_5000_runs();
  for (auto _ : state) {
    auto page = store.list_runs({}, 0, 51, bs::ListOrder::kNewestFirst);
    benchmark::DoNotOptimize(page);
  }
}
BENCHMARK(BM_ListNewest50Of5000)->Unit(benchmark::kMicrosecond);

void BM_ListNewest50Of5000ByState(benchmark::State& state) {
  bs::Store& store = store_of_5000_runs();
  for (auto _ : state) {
    auto page =
        store.list_runs({.state = bs::RunState::kQueued}, 0, 51, bs::ListOrder::kNewestFirst);
    benchmark::DoNotOptimize(page);
  }
}
BENCHMARK(BM_ListNewest50Of5000ByState)->Unit(benchmark::kMicrosecond);

void BM_ListAll5000ThenKeepNewest50(benchmark::State& state) {
  bs::Store& store = store_of_5000_runs();
  for (auto _ : state) {
    std::vector<bs::RunRecord> all;
    std::int64_t after = 0;
    while (true) {
      auto page = store.list_runs({}, after, 1000);
      if (page.empty()) break;
      after = page.back().id;
      all.insert(all.end(), std::make_move_iterator(page.begin()),
                 std::make_move_iterator(page.end()));
    }
    all.erase(all.begin(), all.end() - 50);
    benchmark::DoNotOptimize(all);
  }
}
BENCHMARK(BM_ListAll5000ThenKeepNewest50)->Unit(benchmark::kMillisecond);

void BM_ListNewest50Of500Batches(benchmark::State& state) {
  bs::Store& store = store_of_5000_runs();
  for (auto _ : state) {
    auto page = store.list_batches({}, 0, 51, bs::ListOrder::kNewestFirst);
    benchmark::DoNotOptimize(page);
  }
}
BENCHMARK(BM_ListNewest50Of500Batches)->Unit(benchmark::kMicrosecond);
