// The database schema as an ordered list of migrations. Migration i (from 0) takes a
// database at PRAGMA user_version i to version i + 1; a migration, once released, is never
// edited: changes go into a new one appended to the list.
#pragma once

#include <span>
#include <string_view>

namespace basintwin::server {

std::span<const std::string_view> schema_migrations();

}  // namespace basintwin::server
