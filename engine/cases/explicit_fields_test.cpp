// Derived fields and edits (issue 22, item 1): a sweep or an override of a catalogue case, or
// of its canonical spec, starts from the fields that were fixed, so the fields the schema
// derives follow the edit. The expected values are the schema's rules of docs/cases.md
// worked by hand: band [0.5, 2.5] / Tp, n_frequencies = ceil(band * 2 * duration) + 1 (a
// repeat period of twice the duration), 15 directions when spread and 1 when not. The
// issue's own figures: F11 at Tp 1.6 s validates to 0.3125 / 1.5625 Hz and 151 components.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/cases/catalog.hpp"
#include "engine/cases/derived.hpp"
#include "engine/cases/explicit_fields.hpp"

namespace bc = basintwin::cases;
using nlohmann::json;

namespace {

const bc::Catalog& catalog() { return bc::Catalog::builtin(); }

json canonical(const std::string& name) {
  const bc::CaseSpec* c = catalog().find_case(name);
  EXPECT_NE(c, nullptr) << name;
  return bc::to_json(*c);
}

bc::CaseSpec edited(const json& base, std::vector<bc::FieldOverride> overrides) {
  const auto result = bc::parse_with_overrides(base, overrides, catalog());
  EXPECT_TRUE(result.ok()) << result.message();
  return result.value.value_or(bc::CaseSpec{});
}

// The count the schema's rule gives by hand for a band and duration.
int twice_duration_count(double f_min, double f_max, double duration) {
  return static_cast<int>(std::ceil((f_max - f_min) * 2.0 * duration - 1e-9)) + 1;
}

TEST(ExplicitFields, EveryCatalogueCaseKeepsItsSpecWithoutItsDerivedFields) {
  // Dropping what holds the derived value loses nothing: the canonical text is the same.
  for (const auto& c : catalog().cases()) {
    const json full = bc::to_json(c);
    for (const json& reduced : {bc::explicit_fields(full, catalog()),
                                bc::explicit_fields(full, [](const std::string& id) {
                                  return catalog().find_basin(id);
                                })}) {
      const auto again =
          bc::parse_case(reduced, [](const std::string& id) { return catalog().find_basin(id); });
      ASSERT_TRUE(again.ok()) << c.name << ": " << again.message();
      EXPECT_EQ(bc::canonical_text(*again.value), bc::canonical_text(c)) << c.name;
    }
    // The catalogue's own document (the explicit spec the server hands out) too.
    const json* document = catalog().find_case_document(c.name);
    ASSERT_NE(document, nullptr) << c.name;
    const auto from_document =
        bc::parse_case(*document, [](const std::string& id) { return catalog().find_basin(id); });
    ASSERT_TRUE(from_document.ok()) << c.name;
    EXPECT_EQ(bc::canonical_text(*from_document.value), bc::canonical_text(c)) << c.name;
  }
}

TEST(ExplicitFields, TheCanonicalSpecLosesItsDerivedFieldsAndKeepsTheCataloguesOwn) {
  const json reduced = bc::explicit_fields(canonical("F14"), catalog());
  for (const char* derived : {"n_frequencies", "f_min_hz", "f_max_hz", "n_directions"}) {
    EXPECT_FALSE(reduced["wave"].contains(derived)) << derived;
  }
  EXPECT_FALSE(reduced.contains("gauges"));
  // Fixed by the catalogue's file: the paper's focus point and time.
  EXPECT_EQ(reduced["wave"]["focus_time"], 30.0);
  EXPECT_EQ(reduced["wave"]["focus_x"], 7.73);
  // Without the catalogue, the focus time holds the derived value (half of 60 s) and goes.
  const json plain = bc::explicit_fields(
      canonical("F14"), [](const std::string& id) { return catalog().find_basin(id); });
  EXPECT_FALSE(plain["wave"].contains("focus_time"));
}

TEST(ExplicitFields, ATpSweepOfF11GetsTheBandOfTheNewTp) {
  // The issue: F11 swept to Tp 1.6 s kept F11's band (0.247, 1.235 Hz, 120 components).
  for (const json& base : {canonical("F11"), *catalog().find_case_document("F11")}) {
    const bc::CaseSpec s = edited(base, {{"wave.tp", 1.6, "tp_s[0]"}});
    EXPECT_DOUBLE_EQ(s.wave.f_min_hz, 0.3125);
    EXPECT_DOUBLE_EQ(s.wave.f_max_hz, 1.5625);
    EXPECT_EQ(s.wave.n_frequencies, 151);
    EXPECT_EQ(s.wave.n_frequencies, twice_duration_count(0.3125, 1.5625, 60.0));
  }
}

TEST(ExplicitFields, ADurationOf200sValidatesWithTheCountItNeeds) {
  // The issue: F14 with duration 200 s was refused over wave.n_frequencies (108, the count
  // of 60 s) although the user never touched it.
  const bc::CaseSpec s = edited(canonical("F14"), {{"duration", 200.0, "--set duration"}});
  EXPECT_EQ(s.duration, 200.0);
  EXPECT_EQ(s.wave.n_frequencies, twice_duration_count(s.wave.f_min_hz, s.wave.f_max_hz, 200.0));
  EXPECT_EQ(s.wave.focus_time, 30.0);  // the catalogue fixes it
  // The canonical F14 already edited (duration 200 s, the rest as the catalogue derived it)
  // is read the same way.
  json copy = canonical("F14");
  copy["duration"] = 200.0;
  const bc::CaseSpec again = edited(copy, {{"wave.phase_deg", 180.0, "phases_deg[1]"}});
  EXPECT_EQ(again.wave.n_frequencies, s.wave.n_frequencies);
}

TEST(ExplicitFields, TheDocumentedLongestRunIsReachableForF14) {
  // docs/cases.md: 0 < duration <= 3600 s. Twice the duration needs 6416 components for
  // F14's band (> 4096), the duration itself 3209: the default stops at 4096.
  const bc::CaseSpec s = edited(canonical("F14"), {{"duration", 3600.0, "--set duration"}});
  EXPECT_EQ(s.wave.n_frequencies, bc::kMaxFrequencies);
  EXPECT_GE(s.wave.n_frequencies,
            bc::minimum_frequency_count(s.wave.f_min_hz, s.wave.f_max_hz, 3600.0));
}

TEST(ExplicitFields, SpreadingSweepsGoBothWays) {
  // The docs' example sweeps F14 (long-crested) to 20 deg: the direction count follows.
  const bc::CaseSpec spread =
      edited(canonical("F14"), {{"wave.spreading_deg", 20.0, "spreading_deg[1]"}});
  EXPECT_EQ(spread.wave.n_directions, 15);
  // And F14s (its file writes n_directions: 15, the default) back to long-crested.
  const bc::CaseSpec narrow =
      edited(canonical("F14s"), {{"wave.spreading_deg", 0.0, "spreading_deg[0]"}});
  EXPECT_EQ(narrow.wave.n_directions, 1);
  const bc::CaseSpec narrow_doc = edited(*catalog().find_case_document("F14s"),
                                         {{"wave.spreading_deg", 0.0, "spreading_deg[0]"}});
  EXPECT_EQ(narrow_doc.wave.n_directions, 1);
}

TEST(ExplicitFields, AFieldTheUserFixedStaysAndAConflictNamesBoth) {
  json base = canonical("F14s");
  base["name"] = "my-spread";
  base["wave"]["n_directions"] = 9;  // fixed by the user, not the derived 15
  const bc::CaseSpec kept = edited(base, {{"wave.spreading_deg", 30.0, "spreading_deg[0]"}});
  EXPECT_EQ(kept.wave.n_directions, 9);
  const auto refused =
      bc::parse_with_overrides(base, {{"wave.spreading_deg", 0.0, "spreading_deg[1]"}}, catalog());
  ASSERT_FALSE(refused.ok());
  const std::string message = refused.message();
  EXPECT_NE(message.find("wave.n_directions = 9"), std::string::npos) << message;
  EXPECT_NE(message.find("wave.spreading_deg = 0"), std::string::npos) << message;
  EXPECT_NE(message.find("spreading_deg[1]"), std::string::npos) << message;
  EXPECT_EQ(refused.errors.front().field, "wave.n_directions");
}

TEST(ExplicitFields, AnOverrideOutOfRangeIsReportedOnItsOwnField) {
  const auto refused =
      bc::parse_with_overrides(canonical("F11"), {{"wave.tp", -1.0, "tp_s[0]"}}, catalog());
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.errors.front().field, "wave.tp");
  EXPECT_EQ(refused.message().find("conflicts"), std::string::npos) << refused.message();
}

TEST(ExplicitFields, PointersOfDottedFields) {
  EXPECT_EQ(bc::json_pointer_of("wave.tp"), "/wave/tp");
  EXPECT_EQ(bc::json_pointer_of("duration"), "/duration");
  EXPECT_EQ(bc::json_pointer_of("wave.components[2].omega"), "/wave/components/2/omega");
  EXPECT_EQ(bc::json_pointer_of("gauges[0]"), "/gauges/0");
}

}  // namespace
