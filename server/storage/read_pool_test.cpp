// The store's read pool (StoreOptions::read_connections): read calls run on read-only WAL
// connections, so a fetch completes while a write transaction is open on the writer (checked
// on the order of events, not on timing), sees the last committed snapshot, and returns
// exactly the stored samples (bit for bit, and the FNV-1a 64 of what it returns equals the
// checksum recorded at write time); whole channels read as stored bytes (the fetch path) in
// one snapshot. The control case, reads sharing the writer's connection
// (read_connections = 0), shows the same test failing: there the read waits for the commit.
#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "server/storage/sqlite.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using basintwin::testing::TempDirTest;
using namespace std::chrono_literals;

NewRun simulated_run(int i) {
  NewRun run;
  run.case_name = "F11";
  run.spec_json = "{\"i\":" + std::to_string(i) + "}";
  run.spec_hash = run.spec_json;
  run.engine_version = "engine-1";
  return run;
}

Channel sine_channel(const std::string& name, std::size_t count, double phase) {
  Channel channel{name, 0.0, 0.005, {}};
  for (std::size_t i = 0; i < count; ++i) {
    channel.values.push_back(std::sin(0.01 * static_cast<double>(i) + phase) +
                             1e-12 * static_cast<double>(i));
  }
  return channel;
}

std::vector<Channel> run_channels(int count, std::size_t samples) {
  std::vector<Channel> channels;
  for (int c = 0; c < count; ++c)
    channels.push_back(sine_channel("ch." + std::to_string(c), samples, c));
  return channels;
}

// The FNV-1a 64 checksum computed here from the returned doubles, independently of the
// store's codec: offset basis 0xcbf29ce484222325, prime 0x100000001b3, over the samples'
// little-endian bytes (docs/server.md, Storage).
std::string fnv1a64(const std::vector<double>& values) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const double v : values) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int b = 0; b < 8; ++b) {
      h ^= (bits >> (8 * b)) & 0xFF;
      h *= 0x100000001b3ULL;
    }
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

std::int64_t completed_run(Store& store, int i, const std::vector<Channel>& channels) {
  const auto batch = store.create_batch({BatchKind::kSingle, "", {0}, 1, "{}"}, {simulated_run(i)});
  const std::int64_t id = batch->run_ids.at(0);
  EXPECT_TRUE(store.mark_running(id));
  EXPECT_TRUE(store.complete_run(id, channels, ""));
  return id;
}

// Holds the next write transaction open (inside complete_run, after its channels are
// inserted, before the commit) until the test releases it or `bound` passes, and records
// the order of "write open", "read done" and "write resumes" (towards its commit).
class WriteHold {
 public:
  explicit WriteHold(std::chrono::milliseconds bound) : bound_(bound) {}

  std::function<void()> hook() {
    return [this] {
      std::unique_lock lock(mutex_);
      if (!armed_) return;
      armed_ = false;
      events_.push_back("write open");
      changed_.notify_all();
      changed_.wait_for(lock, bound_, [&] { return released_; });
      // Still inside the transaction, holding the writer's mutex: the commit follows.
      events_.push_back("write resumes");
    };
  }
  void arm() {
    std::lock_guard lock(mutex_);
    armed_ = true;
  }
  bool wait_open(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return !events_.empty(); });
  }
  void record(const std::string& event) {
    std::lock_guard lock(mutex_);
    events_.push_back(event);
  }
  void release() {
    std::lock_guard lock(mutex_);
    released_ = true;
    changed_.notify_all();
  }
  std::vector<std::string> events() {
    std::lock_guard lock(mutex_);
    return events_;
  }

 private:
  std::chrono::milliseconds bound_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool armed_ = false;
  bool released_ = false;
  std::vector<std::string> events_;
};

class ReadPoolTest : public TempDirTest {};

TEST_F(ReadPoolTest, AFetchCompletesWhileAWriteTransactionIsOpen) {
  // The writer waits up to 60 s for the reader: far longer than any read, so a read that
  // waited for the commit would show up as "write resumes" before "read done".
  WriteHold hold(60s);
  StoreOptions options;
  options.read_connections = 2;
  options.on_channels_written = hold.hook();
  Store store(temp_path(), options);
  const auto stored = run_channels(30, 12001);
  const std::int64_t done = completed_run(store, 0, stored);
  const auto batch = store.create_batch({BatchKind::kSingle, "", {0}, 1, "{}"}, {simulated_run(1)});
  const std::int64_t writing = batch->run_ids.at(0);
  ASSERT_TRUE(store.mark_running(writing));

  hold.arm();
  std::thread writer(
      [&] { EXPECT_TRUE(store.complete_run(writing, run_channels(30, 12001), "")); });
  ASSERT_TRUE(hold.wait_open(60s)) << "the write transaction never opened";

  // The whole stored run, its record and listings, fetched during the open write.
  const ChannelOwner owner{ChannelOwnerKind::kRun, done};
  const auto infos = store.list_channels(owner);
  ASSERT_EQ(infos.size(), stored.size());
  for (std::size_t c = 0; c < stored.size(); ++c) {
    const auto channel = store.read_channel(owner, infos[c].name);
    ASSERT_TRUE(channel.has_value());
    EXPECT_EQ(channel->values, stored[c].values) << infos[c].name;
  }
  // The snapshot is the last commit: the run being written is still RUNNING, without channels.
  EXPECT_EQ(store.get_run(writing)->state, RunState::kRunning);
  EXPECT_TRUE(store.list_channels({ChannelOwnerKind::kRun, writing}).empty());
  EXPECT_EQ(store.list_runs({}, 0, 10).size(), 2u);
  EXPECT_EQ(store.get_batch(batch->id)->state, RunState::kRunning);
  hold.record("read done");
  hold.release();
  writer.join();

  EXPECT_EQ(hold.events(), (std::vector<std::string>{"write open", "read done", "write resumes"}));
  // After the commit every reader sees it.
  EXPECT_EQ(store.get_run(writing)->state, RunState::kSucceeded);
  EXPECT_EQ(store.list_channels({ChannelOwnerKind::kRun, writing}).size(), 30u);
}

TEST_F(ReadPoolTest, WithoutThePoolAFetchWaitsForTheCommit) {
  // The control: reads on the writer's connection queue behind its mutex. The writer gives
  // the reader 1 s, then commits; the read completes only after that.
  WriteHold hold(1000ms);
  StoreOptions options;
  options.read_connections = 0;
  options.on_channels_written = hold.hook();
  Store store(temp_path(), options);
  const std::int64_t done = completed_run(store, 0, run_channels(2, 100));
  const auto batch = store.create_batch({BatchKind::kSingle, "", {0}, 1, "{}"}, {simulated_run(1)});
  const std::int64_t writing = batch->run_ids.at(0);
  ASSERT_TRUE(store.mark_running(writing));

  hold.arm();
  std::thread writer([&] { EXPECT_TRUE(store.complete_run(writing, run_channels(2, 100), "")); });
  ASSERT_TRUE(hold.wait_open(60s));
  EXPECT_TRUE(store.read_channel({ChannelOwnerKind::kRun, done}, "ch.0").has_value());
  hold.record("read done");
  hold.release();
  writer.join();
  EXPECT_EQ(hold.events(), (std::vector<std::string>{"write open", "write resumes", "read done"}));
}

TEST_F(ReadPoolTest, ConcurrentFetchesReturnTheStoredSamplesAndChecksums) {
  // More reader threads than connections: every fetch waits for an idle connection, none
  // fails, and each returns the exact samples. Chunks of 5000 samples, so 12001-sample
  // channels span three BLOBs and windows cross chunk boundaries.
  StoreOptions options;
  options.chunk_samples = 5000;
  options.read_connections = 2;
  Store store(temp_path(), options);
  const auto stored = run_channels(8, 12001);
  const std::int64_t id = completed_run(store, 0, stored);
  const ChannelOwner owner{ChannelOwnerKind::kRun, id};
  const auto infos = store.list_channels(owner);
  ASSERT_EQ(infos.size(), stored.size());

  std::vector<std::thread> readers;
  std::vector<int> mismatches(4, 0);
  for (int t = 0; t < 4; ++t) {
    readers.emplace_back([&, t] {
      for (int rep = 0; rep < 5; ++rep) {
        for (std::size_t c = 0; c < stored.size(); ++c) {
          const auto channel = store.read_channel(owner, infos[c].name);
          if (!channel || channel->values != stored[c].values ||
              fnv1a64(channel->values) != infos[c].checksum) {
            ++mismatches[t];
          }
          const auto window = store.read_samples(infos[c].id, 4990 + t, 5020);
          if (window != std::vector<double>(stored[c].values.begin() + 4990 + t,
                                            stored[c].values.begin() + 4990 + t + 5020)) {
            ++mismatches[t];
          }
        }
      }
    });
  }
  for (auto& reader : readers) reader.join();
  EXPECT_EQ(mismatches, (std::vector<int>{0, 0, 0, 0}));
  for (std::size_t c = 0; c < stored.size(); ++c) {
    EXPECT_EQ(fnv1a64(stored[c].values), infos[c].checksum) << infos[c].name;
  }
  // Bit-exact also for values == cannot tell apart: -0.0 and NaN payloads.
  Channel awkward{"awkward", 0.0, 0.01, {-0.0, std::nan("7"), 1e-310, -1.0}};
  const auto batch = store.create_batch({BatchKind::kSingle, "", {0}, 1, "{}"}, {simulated_run(9)});
  store.mark_running(batch->run_ids[0]);
  store.complete_run(batch->run_ids[0], {awkward}, "");
  const auto back = store.read_channel({ChannelOwnerKind::kRun, batch->run_ids[0]}, "awkward");
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->values.size(), awkward.values.size());
  for (std::size_t i = 0; i < awkward.values.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back->values[i]),
              std::bit_cast<std::uint64_t>(awkward.values[i]))
        << i;
  }
}

TEST_F(ReadPoolTest, ACorruptChunkIsReportedThroughThePool) {
  StoreOptions options;
  options.chunk_samples = 16;
  Store store(temp_path(), options);
  const std::int64_t id = completed_run(store, 0, {sine_channel("heave", 40, 0.0)});
  {
    sqlite::Connection raw(store.database_path());
    raw.exec("UPDATE channel_chunks SET data = zeroblob(length(data)) WHERE chunk_index = 1");
  }
  EXPECT_THROW(
      {
        try {
          store.read_channel({ChannelOwnerKind::kRun, id}, "heave");
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("'heave'"), std::string::npos) << e.what();
          EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  {
    // A chunk cut short (a torn write): too few samples, named as corrupt too.
    sqlite::Connection raw(store.database_path());
    raw.exec("UPDATE channel_chunks SET data = substr(data, 1, 32) WHERE chunk_index = 2");
  }
  EXPECT_THROW(store.read_channel({ChannelOwnerKind::kRun, id}, "heave"), std::runtime_error);
  EXPECT_THROW(
      store.read_samples(store.find_channel({ChannelOwnerKind::kRun, id}, "heave")->id, 30, 10),
      std::runtime_error);
}

// read_channels_bytes (the fetch path): every channel or the named ones in the asked order,
// in one snapshot during an open write, each one's bytes the little-endian encoding of the
// stored doubles (encoded here independently of the store's codec), handed to verified()
// one by one before the next is placed; a missing name reads nothing; a corrupt channel
// throws after the channels before it were verified.
std::vector<std::uint8_t> little_endian(const std::vector<double>& values) {
  std::vector<std::uint8_t> bytes;
  for (const double v : values) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int b = 0; b < 8; ++b) bytes.push_back(static_cast<std::uint8_t>(bits >> (8 * b)));
  }
  return bytes;
}

struct BytesReader {
  std::vector<std::vector<std::uint8_t>> buffers;
  std::vector<std::string> events;
  Store::ChannelBytesSink sink() {
    return {[this](const ChannelInfo& info) {
              events.push_back("place " + info.name);
              buffers.emplace_back(static_cast<std::size_t>(info.sample_count) * 8, 0xAB);
              return std::span<std::uint8_t>(buffers.back());
            },
            [this](const ChannelInfo& info) { events.push_back("verified " + info.name); }};
  }
};

TEST_F(ReadPoolTest, WholeChannelsAsStoredBytesInOneSnapshot) {
  WriteHold hold(60s);
  StoreOptions options;
  options.chunk_samples = 5000;  // 12,001 samples: three chunks per channel
  options.on_channels_written = hold.hook();
  Store store(temp_path(), options);
  auto stored = run_channels(3, 12001);
  stored.push_back({"empty", 0.0, 0.01, {}});
  stored.push_back({"awkward", 0.0, 0.01, {-0.0, std::nan("7"), 1e-310, -1.0}});
  const std::int64_t id = completed_run(store, 0, stored);
  const ChannelOwner owner{ChannelOwnerKind::kRun, id};
  const auto batch = store.create_batch({BatchKind::kSingle, "", {0}, 1, "{}"}, {simulated_run(1)});
  ASSERT_TRUE(store.mark_running(batch->run_ids.at(0)));
  hold.arm();
  std::thread writer(
      [&] { EXPECT_TRUE(store.complete_run(batch->run_ids.at(0), run_channels(3, 100), "")); });
  ASSERT_TRUE(hold.wait_open(60s));

  BytesReader all;
  const auto read = store.read_channels_bytes(owner, {}, all.sink());
  hold.record("read done");
  hold.release();
  writer.join();
  EXPECT_EQ(hold.events(), (std::vector<std::string>{"write open", "read done", "write resumes"}));
  ASSERT_FALSE(read.missing.has_value());
  ASSERT_EQ(read.channels.size(), stored.size());
  std::vector<std::string> expected_events;
  for (std::size_t c = 0; c < stored.size(); ++c) {
    EXPECT_EQ(read.channels[c].name, stored[c].name);
    EXPECT_EQ(read.channels[c].sample_count, static_cast<std::int64_t>(stored[c].values.size()));
    EXPECT_EQ(all.buffers[c], little_endian(stored[c].values)) << stored[c].name;
    expected_events.push_back("place " + stored[c].name);
    expected_events.push_back("verified " + stored[c].name);
  }
  EXPECT_EQ(all.events, expected_events);

  BytesReader some;
  const auto named = store.read_channels_bytes(owner, {"awkward", "ch.1"}, some.sink());
  ASSERT_EQ(named.channels.size(), 2u);
  EXPECT_EQ(named.channels[0].name, "awkward");
  EXPECT_EQ(named.channels[1].name, "ch.1");
  EXPECT_EQ(some.buffers[0], little_endian(stored[4].values));
  EXPECT_EQ(some.buffers[1], little_endian(stored[1].values));

  BytesReader none;
  const auto missing = store.read_channels_bytes(owner, {"ch.0", "surge"}, none.sink());
  EXPECT_EQ(missing.missing, std::optional<std::string>("surge"));
  EXPECT_EQ(missing.channels.size(), stored.size()) << "every channel, for the message";
  EXPECT_TRUE(none.events.empty()) << "nothing is read when a name is missing";

  {
    sqlite::Connection raw(store.database_path());
    raw.exec(
        "UPDATE channel_chunks SET data = zeroblob(length(data)) WHERE chunk_index = 1 AND "
        "channel_id = " +
        std::to_string(read.channels[1].id));
  }
  BytesReader corrupt;
  try {
    store.read_channels_bytes(owner, {}, corrupt.sink());
    FAIL() << "a corrupt channel was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'ch.1'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(corrupt.events,
            (std::vector<std::string>{"place ch.0", "verified ch.0", "place ch.1"}));
}

TEST_F(ReadPoolTest, ReadConnectionsAreReadOnlyAndTheSizeIsChecked) {
  Store store(temp_path());
  sqlite::Connection reader(store.database_path(), sqlite::Connection::Access::kReadOnly);
  EXPECT_EQ(reader.query_int("SELECT COUNT(*) FROM runs"), 0);
  try {
    reader.exec("DELETE FROM runs");
    FAIL() << "a read-only connection wrote";
  } catch (const sqlite::Error& e) {
    EXPECT_EQ(e.code() & 0xFF, 8) << e.what();  // SQLITE_READONLY
  }
  for (const int bad : {-1, kMaxReadConnections + 1}) {
    StoreOptions options;
    options.read_connections = bad;
    try {
      Store refused(temp_path(), options);
      FAIL() << "read_connections = " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("read_connections = " + std::to_string(bad)), std::string::npos) << what;
      EXPECT_NE(what.find("[0, 64]"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace basintwin::server
