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
  const std::int64_t chunk = options_.chunk_samples;
  for (const Channel& channel : channels) {
    const auto count = static_cast<std::int64_t>(channel.values.size());
    const std::int64_t chunk_count = (count + chunk - 1) / chunk;
    ChannelChecksum checksum;
    DataHash data_hash;
    std::vector<std::vector<std::uint8_t>> blobs;
    blobs.reserve(static_cast<std::size_t>(chunk_count));
    for (std::int64_t c = 0; c < chunk_count; ++c) {
      const std::int64_t first = c * chunk;
      const std::int64_t size = std::min(chunk, count - first);
      blobs.push_back(encode_float64_le(
          std::span<const double>(channel.values).subspan(first, static_cast<std::size_t>(size))));
      checksum.update(blobs.back());
      data_hash.update(blobs.back());
    }
    insert_channel.reset();
    insert_channel.bind(1, owner_kind_name(owner.kind))
        .bind(2, owner.id)
        .bind(3, channel.name)
        .bind(4, channel.start_time)
        .bind(5, channel.dt)
        .bind(6, count)
        .bind(7, chunk)
        .bind(8, chunk_count)
        .bind(9, checksum.hex())
        .bind(10, data_hash.hex())
        .run();
    const std::int64_t channel_id = connection_.last_insert_rowid();
    for (std::int64_t c = 0; c < chunk_count; ++c) {
      insert_chunk.reset();
      insert_chunk.bind(1, channel_id).bind(2, c).bind_blob(3, blobs[c]).run();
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

std::optional<Channel> Store::read_channel(ChannelOwner owner, const std::string& name) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<Channel> {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                             " FROM channels WHERE owner_kind = ? AND owner_id = ? AND name = ?");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id).bind(3, name);
    if (!select.step()) return std::nullopt;
    const ChannelInfo info = read_channel_info(select);
    // Verified with the fast hash when the channel has one (written since schema version
    // 3), else with its FNV-1a checksum.
    const std::optional<std::string> stored_hash = select.column_optional_text(8);
    const auto corrupt = [&](const std::string& what) {
      return std::runtime_error("channel '" + name + "' (id " + std::to_string(info.id) +
                                ") is corrupt: " + what);
    };
    Channel channel{info.name, info.start_time, info.dt, {}};
    // The samples go from the database pages straight into the channel's vector (one copy):
    // its bytes are the stored little-endian float64s on a little-endian host.
    channel.values.resize(static_cast<std::size_t>(info.sample_count));
    const std::span<std::uint8_t> bytes(reinterpret_cast<std::uint8_t*>(channel.values.data()),
                                        channel.values.size() * sizeof(double));
    Statement chunks(db,
                     "SELECT rowid, chunk_index FROM channel_chunks WHERE channel_id = ? ORDER BY "
                     "chunk_index");
    chunks.bind(1, info.id);
    ChannelChecksum checksum;
    DataHash data_hash;
    std::int64_t expected_index = 0;
    std::size_t filled = 0;
    {
      sqlite::BlobReader blob(db, "channel_chunks", "data");
      while (chunks.step()) {
        if (chunks.column_int(1) != expected_index++) {
          throw std::runtime_error("channel '" + name + "' (id " + std::to_string(info.id) +
                                   ") is missing chunk " + std::to_string(expected_index - 1));
        }
        const auto size = static_cast<std::size_t>(blob.open(chunks.column_int(0)));
        if (size % 8 != 0 || size > bytes.size() - filled) {
          throw corrupt("chunk " + std::to_string(expected_index - 1) + " has " +
                        std::to_string(size) + " bytes, " + std::to_string(bytes.size() - filled) +
                        " expected at most");
        }
        const auto part = bytes.subspan(filled, size);
        blob.read(part, 0);
        if (stored_hash) {
          data_hash.update(part);
        } else {
          checksum.update(part);
        }
        filled += size;
      }
    }
    const std::string found = stored_hash ? data_hash.hex() : checksum.hex();
    const std::string& expected = stored_hash ? *stored_hash : info.checksum;
    if (filled != bytes.size() || found != expected) {
      throw corrupt(std::to_string(filled / 8) + " samples with " +
                    (stored_hash ? "data hash " : "checksum ") + found + ", stored " +
                    std::to_string(info.sample_count) + " with " + expected);
    }
    to_host_order(channel.values);
    return channel;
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
