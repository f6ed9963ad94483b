// Case-schema expectations for the tests of engine/cases: a case document parsed with the
// built-in catalogue, and an expected error on one field whose message names given fragments
// (every rule's error names the field, the value and what is allowed: docs/cases.md).
// Header-only: it needs basintwin::cases, which the helpers' library does not link.
#pragma once

#include <gtest/gtest.h>

#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/cases/catalog.hpp"

namespace basintwin::testing {

// The document as the server would read it (files only through `files`).
inline cases::ParseResult<cases::CaseSpec> parse_case(const nlohmann::json& doc,
                                                      const cases::FileReader& files = {}) {
  return cases::Catalog::builtin().parse(doc.dump(), files);
}

// Expects the document refused, with an error on `field` whose message contains each of the
// fragments (other errors may come with it).
inline void expect_case_error(const nlohmann::json& doc, const std::string& field,
                              std::initializer_list<std::string> fragments,
                              const cases::FileReader& files = {}) {
  const auto result = parse_case(doc, files);
  ASSERT_FALSE(result.ok()) << "accepted: " << doc.dump();
  bool found = false;
  for (const auto& e : result.errors) {
    if (e.field != field) continue;
    found = true;
    for (const auto& f : fragments) {
      EXPECT_NE(e.message().find(f), std::string::npos) << e.message() << " lacks " << f;
    }
  }
  EXPECT_TRUE(found) << "no error on " << field << "; got: " << result.message();
}

}  // namespace basintwin::testing
