// The channels and chunks tables: writing and reading samples, verified by their hashes.
#include "server/storage/store_rows.hpp"

namespace basintwin::server {

using namespace store_rows;

void Store::insert_channels_locked(ChannelOwner owner, const std::vector<Channel>& channels) {
  Statement insert_channel(connection_,
                           "INSERT INTO channels (owner_kind, owner_id, name, start_time, dt, "
                           "sample_count, chunk_samples, chunk_count, checksum, data_hash) "
                           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  Statement insert_chunk(connection_,
                         "INSERT INTO channel_chunks (channel_id, chunk_index, data) "
                         "VALUES (?, ?, ?)");
  // Each channel's stored bytes (little-endian float64): on a little-endian host the
  // samples' own memory, bound to the statements without a copy; an encoded copy otherwise.
  std::vector<std::vector<std::uint8_t>> encoded;
  std::vector<std::span<const std::uint8_t>> bytes;
  bytes.reserve(channels.size());
  if constexpr (std::endian::native == std::endian::little) {
    for (const Channel& channel : channels) {
      bytes.emplace_back(reinterpret_cast<const std::uint8_t*>(channel.values.data()),
                         channel.values.size() * sizeof(double));
    }
  } else {
    encoded.reserve(channels.size());
    for (const Channel& channel : channels) {
      encoded.push_back(encode_float64_le(channel.values));
      bytes.emplace_back(encoded.back());
    }
  }
  // The public checksums (FNV-1a of each channel's bytes, several channels at a time).
  const std::vector<std::uint64_t> checksums = channel_checksums(bytes);
  const std::int64_t chunk = options_.chunk_samples;
  for (std::size_t index = 0; index < channels.size(); ++index) {
    const Channel& channel = channels[index];
    const auto count = static_cast<std::int64_t>(channel.values.size());
    const std::int64_t chunk_count = (count + chunk - 1) / chunk;
    DataHash data_hash;
    data_hash.update(bytes[index]);
    insert_channel.reset();
    insert_channel.bind(1, owner_kind_name(owner.kind))
        .bind(2, owner.id)
        .bind(3, channel.name)
        .bind(4, channel.start_time)
        .bind(5, channel.dt)
        .bind(6, count)
        .bind(7, chunk)
        .bind(8, chunk_count)
        .bind(9, checksum_hex(checksums[index]))
        .bind(10, data_hash.hex())
        .run();
    const std::int64_t channel_id = connection_.last_insert_rowid();
    for (std::int64_t c = 0; c < chunk_count; ++c) {
      const std::int64_t first = c * chunk;
      const std::int64_t size = std::min(chunk, count - first);
      insert_chunk.reset();
      // The bytes outlive the statement (the caller's channels): bound without a copy.
      insert_chunk.bind(1, channel_id)
          .bind(2, c)
          .bind_blob_static(3, bytes[index].subspan(static_cast<std::size_t>(first) * 8,
                                                    static_cast<std::size_t>(size) * 8))
          .run();
    }
  }
  if (options_.on_channels_written) options_.on_channels_written();
}

std::vector<ChannelInfo> Store::list_channels(ChannelOwner owner) {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                             " FROM channels WHERE owner_kind = ? AND owner_id = ? "
                             "ORDER BY id");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id);
    std::vector<ChannelInfo> infos;
    while (select.step()) infos.push_back(read_channel_info(select));
    return infos;
  });
}

std::optional<ChannelInfo> Store::find_channel(ChannelOwner owner, const std::string& name) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<ChannelInfo> {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                             " FROM channels WHERE owner_kind = ? AND owner_id = ? AND "
                             "name = ?");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id).bind(3, name);
    if (!select.step()) return std::nullopt;
    return read_channel_info(select);
  });
}

namespace {

// A channel row (kChannelColumns) and the fast hash it was written with (schema version 3
// on; nullopt for older channels, verified with their FNV-1a checksum).
struct StoredChannel {
  ChannelInfo info;
  std::optional<std::string> data_hash;
};

StoredChannel read_stored_channel(const Statement& row) {
  return {read_channel_info(row), row.column_optional_text(8)};
}

// A channel's chunk rows in order (bound to its id).
constexpr const char* kChunksSql =
    "SELECT rowid, chunk_index FROM channel_chunks WHERE channel_id = ? ORDER BY chunk_index";

// Copies the chunks of a stored channel, in order, into `bytes` (exactly sample_count * 8
// bytes) with the incremental blob API (one copy from the database pages), and verifies
// them with the channel's hash. `chunks` is kChunksSql prepared, `blob` a reader of
// channel_chunks.data on the same connection; both are reused from channel to channel.

void read_chunks_into(Statement& chunks, sqlite::BlobReader& blob, const StoredChannel& stored,
                      std::span<std::uint8_t> bytes) {
  const ChannelInfo& info = stored.info;
  const auto corrupt = [&](const std::string& what) {
    return std::runtime_error("channel '" + info.name + "' (id " + std::to_string(info.id) +
                              ") is corrupt: " + what);
  };
  chunks.reset();
  chunks.bind(1, info.id);
  ChannelChecksum checksum;
  DataHash data_hash;
  std::int64_t expected_index = 0;
  std::size_t filled = 0;
  while (chunks.step()) {
    if (chunks.column_int(1) != expected_index++) {
      throw std::runtime_error("channel '" + info.name + "' (id " + std::to_string(info.id) +
                               ") is missing chunk " + std::to_string(expected_index - 1));
    }
    const auto size = static_cast<std::size_t>(blob.open(chunks.column_int(0)));
    if (size % 8 != 0 || size > bytes.size() - filled) {
      throw corrupt("chunk " + std::to_string(expected_index - 1) + " has " + std::to_string(size) +
                    " bytes, " + std::to_string(bytes.size() - filled) + " expected at most");
    }
    const auto part = bytes.subspan(filled, size);
    blob.read(part, 0);
    if (stored.data_hash) {
      data_hash.update(part);
    } else {
      checksum.update(part);
    }
    filled += size;
  }
  const std::string found = stored.data_hash ? data_hash.hex() : checksum.hex();
  const std::string& expected = stored.data_hash ? *stored.data_hash : info.checksum;
  if (filled != bytes.size() || found != expected) {
    throw corrupt(std::to_string(filled / 8) + " samples with " +
                  (stored.data_hash ? "data hash " : "checksum ") + found + ", stored " +
                  std::to_string(info.sample_count) + " with " + expected);
  }
}

}  // namespace

std::optional<Channel> Store::read_channel(ChannelOwner owner, const std::string& name) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<Channel> {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                             " FROM channels WHERE owner_kind = ? AND owner_id = ? AND name = ?");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id).bind(3, name);
    if (!select.step()) return std::nullopt;
    const StoredChannel stored = read_stored_channel(select);
    Channel channel{stored.info.name, stored.info.start_time, stored.info.dt, {}};
    // The samples go from the database pages straight into the channel's vector (one copy):
    // its bytes are the stored little-endian float64s on a little-endian host.
    channel.values.resize(static_cast<std::size_t>(stored.info.sample_count));
    Statement chunks(db, kChunksSql);
    sqlite::BlobReader blob(db, "channel_chunks", "data");
    read_chunks_into(chunks, blob, stored,
                     std::span<std::uint8_t>(reinterpret_cast<std::uint8_t*>(channel.values.data()),
                                             channel.values.size() * sizeof(double)));
    to_host_order(channel.values);
    return channel;
  });
}

Store::ChannelBytesRead Store::read_channels_bytes(ChannelOwner owner,
                                                   const std::vector<std::string>& names,
                                                   const ChannelBytesSink& sink) {
  return with_reader([&](sqlite::Connection& db) {
    ChannelBytesRead result;
    // Every channel row of the owner (a run has tens), then the ones asked, by name.
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                             " FROM channels WHERE owner_kind = ? AND owner_id = ? "
                             "ORDER BY id");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id);
    std::vector<StoredChannel> all;
    while (select.step()) all.push_back(read_stored_channel(select));
    std::vector<const StoredChannel*> asked;
    if (names.empty()) {
      for (const auto& stored : all) asked.push_back(&stored);
    } else {
      for (const auto& name : names) {
        const auto it = std::find_if(all.begin(), all.end(), [&](const StoredChannel& stored) {
          return stored.info.name == name;
        });
        if (it == all.end()) {
          result.missing = name;
          for (auto& stored : all) result.channels.push_back(std::move(stored.info));
          return result;
        }
        asked.push_back(&*it);
      }
    }
    Statement chunks(db, kChunksSql);
    sqlite::BlobReader blob(db, "channel_chunks", "data");
    for (const StoredChannel* stored : asked) {
      const std::span<std::uint8_t> bytes = sink.place(stored->info);
      if (bytes.size() != static_cast<std::size_t>(stored->info.sample_count) * 8) {
        throw std::logic_error("read_channels_bytes: place() gave " + std::to_string(bytes.size()) +
                               " bytes for channel '" + stored->info.name + "' of " +
                               std::to_string(stored->info.sample_count) + " samples");
      }
      read_chunks_into(chunks, blob, *stored, bytes);
      if (sink.verified) sink.verified(stored->info);
      result.channels.push_back(stored->info);
    }
    return result;
  });
}

std::vector<double> Store::read_samples(std::int64_t channel_id, std::int64_t first,
                                        std::int64_t count) {
  return with_reader([&](sqlite::Connection& db) {
    Statement info(db, "SELECT sample_count, chunk_samples FROM channels WHERE id = ?");
    info.bind(1, channel_id);
    if (!info.step()) {
      throw std::runtime_error("no stored channel with id " + std::to_string(channel_id));
    }
    const std::int64_t total = info.column_int(0);
    const std::int64_t chunk = info.column_int(1);
    const std::int64_t from = std::clamp<std::int64_t>(first, 0, total);
    const std::int64_t end =
        std::clamp<std::int64_t>(from + std::max<std::int64_t>(count, 0), from, total);
    std::vector<double> out(static_cast<std::size_t>(end - from));
    if (out.empty()) return out;
    const std::span<std::uint8_t> bytes(reinterpret_cast<std::uint8_t*>(out.data()),
                                        out.size() * sizeof(double));
    Statement chunks(db,
                     "SELECT rowid, chunk_index FROM channel_chunks WHERE channel_id = ? AND "
                     "chunk_index BETWEEN ? AND ? ORDER BY chunk_index");
    chunks.bind(1, channel_id).bind(2, from / chunk).bind(3, (end - 1) / chunk);
    std::int64_t filled = 0;  // samples
    {
      sqlite::BlobReader blob(db, "channel_chunks", "data");
      while (chunks.step()) {
        // Only the part of each chunk inside the window is read.
        const std::int64_t chunk_first = chunks.column_int(1) * chunk;
        const std::int64_t chunk_size = blob.open(chunks.column_int(0)) / 8;
        const std::int64_t lo = std::max(from, chunk_first);
        const std::int64_t hi = std::min(end, chunk_first + chunk_size);
        if (lo != from + filled) break;  // a missing chunk: reported below
        if (hi <= lo) continue;
        blob.read(bytes.subspan(static_cast<std::size_t>(filled) * 8,
                                static_cast<std::size_t>(hi - lo) * 8),
                  (lo - chunk_first) * 8);
        filled += hi - lo;
      }
    }
    if (filled != end - from) {
      throw std::runtime_error("channel id " + std::to_string(channel_id) + " is missing chunks");
    }
    to_host_order(out);
    return out;
  });
}

}  // namespace basintwin::server
