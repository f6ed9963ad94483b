// Driven cases through the server's engine adapter (server/bridge, what `serve` runs): the
// server only sees spec JSON, so a driven case with inline tables canonicalizes and runs
// unchanged, a spec naming a file is refused naming the field (the server cannot read a
// client's files), and a crest/trough pair of a fixed floater decomposes like any other pair.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <stdexcept>

#include "engine/cases/catalog.hpp"
#include "server/bridge/engine_adapter.hpp"

namespace bs = basintwin::server;
namespace bc = basintwin::cases;

namespace {

const bs::Channel& find(const std::vector<bs::Channel>& channels, const std::string& name) {
  for (const auto& c : channels) {
    if (c.name == name) return c;
  }
  throw std::runtime_error("no channel " + name);
}

}  // namespace

TEST(DriversServer, InlineDrivenCaseCanonicalizesAndRuns) {
  bs::CaseEngine engine(bc::Catalog::builtin());
  const std::string spec =
      R"({"name": "forced", "wave": {"type": "still"}, "floater": "tetrasub-1to40",
      "duration": 3, "output_rate_hz": 50, "gauges": ["WG9"],
      "driver": {"mode": "prescribed",
                 "motion": {"type": "table", "table": [[0,0,0,0,0,0,0],[1.5,0,0,0.01,0,0,0],[3,0,0,0,0,0,0]]}}})";
  const std::string canonical = engine.canonicalize(spec);
  EXPECT_NE(canonical.find("\"driver\""), std::string::npos);
  EXPECT_EQ(engine.canonicalize(canonical), canonical);
  const bs::RunOutput out = engine.run(canonical, {});
  EXPECT_NEAR(find(out.channels, "heave").values[75], 0.01, 1e-12);  // t = 1.5 s
  EXPECT_EQ(find(out.channels, "force.Fz.added_mass").values.size(), 151u);
  EXPECT_FALSE(find(out.channels, "tension.ML4").values.empty());
}

TEST(DriversServer, AFileInASubmittedSpecIsRefusedNamingTheField) {
  bs::CaseEngine engine(bc::Catalog::builtin());
  try {
    engine.canonicalize(
        R"({"name": "forced", "wave": {"type": "still"}, "floater": "tetrasub-1to40",
        "driver": {"mode": "prescribed", "motion": {"type": "table", "file": "/etc/motion.csv"}}})");
    FAIL() << "a file path must be refused";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("driver.motion.file = \"/etc/motion.csv\""), std::string::npos) << m;
    EXPECT_NE(m.find("give the motion as \"table\" rows inline"), std::string::npos) << m;
  }
}

TEST(DriversServer, FixedFloaterPairDecomposes) {
  // R14's regular wave on the paper floater held at equilibrium, crest and trough: the
  // linear (odd) part of the surge load is the whole load less its even part, as for any pair.
  bs::CaseEngine engine(bc::Catalog::builtin());
  nlohmann::json spec = nlohmann::json::parse(R"({"name": "fixed-R14", "floater": "tetrasub-1to40",
      "wave": {"type": "regular", "height": 0.1, "period": 2.245}, "duration": 12, "output_rate_hz": 40,
      "gauges": ["WG9"], "driver": {"mode": "fixed"}})");
  std::vector<bs::PhaseMember> members;
  for (double psi : {0.0, 180.0}) {
    spec["wave"]["phase_deg"] = psi;
    const std::string canonical = engine.canonicalize(spec.dump());
    bs::PhaseMember m;
    m.run_id = static_cast<std::int64_t>(psi) + 1;
    m.phase_deg = psi;
    m.spec_json = canonical;
    m.channels = engine.run(canonical, {}).channels;
    members.push_back(std::move(m));
  }
  bs::HarmonicAnalyzer analyzer;
  const bs::DecompositionOutput d = analyzer.analyze(members);
  const auto& odd = find(d.parts, "force.Fx.odd").values;
  const auto& even = find(d.parts, "force.Fx.even").values;
  const auto& crest = find(members[0].channels, "force.Fx").values;
  ASSERT_EQ(odd.size(), crest.size());
  double peak_odd = 0.0, peak_even = 0.0;
  for (std::size_t i = 0; i < odd.size(); ++i) {
    EXPECT_NEAR(odd[i] + even[i], crest[i], 1e-9 * (1.0 + std::abs(crest[i])));
    peak_odd = std::max(peak_odd, std::abs(odd[i]));
    peak_even = std::max(peak_even, std::abs(even[i] - even.front()));
  }
  EXPECT_GT(peak_odd, 1.0);              // the wave-frequency load [N]
  EXPECT_LT(peak_even, 0.5 * peak_odd);  // second order is smaller
  EXPECT_NO_THROW(find(d.parts, "force.Fx.drag.odd"));
}
