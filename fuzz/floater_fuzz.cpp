// Fuzz target: the floater spec parser (engine/floaters). Properties: any JSON document either
// parses or gives errors (never an exception, never a crash); an accepted floater has no
// validation errors, and its JSON form parses again to the same JSON.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "engine/floaters/floater_parser.hpp"
#include "engine/floaters/floater_spec.hpp"
#include "fuzz/fuzz_support.hpp"

namespace bf = basintwin::floaters;
using basintwin::fuzz::fail;
using basintwin::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto doc = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return 0;
  bf::FloaterParseResult parsed;
  try {
    parsed = bf::parse_floater(doc);
  } catch (const std::exception& e) {
    fail(std::string("parse_floater threw instead of returning errors: ") + e.what());
  }
  if (!parsed.ok()) {
    require(!parsed.errors.empty(), "a refused floater has no error");
    return 0;
  }
  require(bf::validation_errors(*parsed.value).empty(), "an accepted floater fails validation");
  const auto json = bf::to_json(*parsed.value);
  const auto again = bf::parse_floater(json);
  if (!again.ok()) fail("the JSON of an accepted floater is refused:\n" + again.message());
  require(bf::to_json(*again.value) == json, "floater to_json/parse is not a fixed point");
  return 0;
}
