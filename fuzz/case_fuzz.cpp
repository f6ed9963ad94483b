// Fuzz target: the case parser that takes every user-defined case and every server submission
// (engine/cases). Properties: any text either parses or gives field errors (never an
// exception, never a crash); an accepted case validates; its canonical text parses again to
// the same canonical text (canonicalisation is idempotent, which the server's reuse key needs).
#include <cstdint>
#include <string>

#include "engine/cases/case_parser.hpp"
#include "engine/cases/catalog.hpp"
#include "fuzz/fuzz_support.hpp"

namespace bc = basintwin::cases;
using basintwin::fuzz::fail;
using basintwin::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto& catalog = bc::Catalog::builtin();
  bc::ParseResult<bc::CaseSpec> parsed;
  try {
    parsed = catalog.parse(text);
  } catch (const std::exception& e) {
    fail(std::string("parse threw instead of returning field errors: ") + e.what());
  }
  if (!parsed.ok()) {
    require(!parsed.errors.empty(), "a refused case has no error");
    for (const auto& e : parsed.errors) require(!e.message().empty(), "an error says nothing");
    return 0;
  }
  require(bc::validate_case(*parsed.value).empty(), "an accepted case fails validate_case");
  const std::string canonical = bc::canonical_text(*parsed.value);
  const auto again = catalog.parse(canonical);
  if (!again.ok()) fail("the canonical text of an accepted case is refused:\n" + again.message());
  require(bc::canonical_text(*again.value) == canonical, "canonical_text is not idempotent");
  return 0;
}
