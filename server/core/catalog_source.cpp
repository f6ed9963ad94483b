#include "server/core/catalog_source.hpp"

namespace basintwin::server {

ServiceError unknown_case(const CatalogSource& source, const std::string& name) {
  return ServiceError(
      ErrorCode::kNotFound,
      "name = \"" + name + "\" is not a catalogue case; known cases: " + source.names(), "name");
}

}  // namespace basintwin::server
