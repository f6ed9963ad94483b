// The calibrated TetraSub showcase (docs/calibration.md, "Showcase"; label soak, so the default
// test run skips it; about 15 to 30 minutes on 2 cores). It fits docs/examples/
// tetrasub-showcase.json (the built-in tetrasub-1to40 on the paper's pitch decay damping and
// its F11 findings, Aliyar et al. 2024 sections 4.5, 7 and 9), writes the fit's outputs to
// $BASINTWIN_SHOWCASE_OUT (default: showcase-out in the working directory), then runs F11,
// F14, F14s, m1F11 and m2F11 as crest/trough pairs (60 s at 200 Hz, trough = phase + 180 deg)
// with the built-in and with the calibrated floater, without refitting, and prints the table
// of the docs (and writes it as predictions.md and predictions.json).
//
// What it asserts is about the fit only, each bound the paper's: the fit ends without FAILURE
// and lowers the cost; the calibrated pitch decays stay at 5-6 % of critical (section 4.5);
// every target is no further from the paper than before. The hold-out predictions (F14, F14s,
// m1F11, m2F11) are reported, not asserted: how well they agree is the finding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/floater_run.hpp"
#include "server/calibration/calibrate.hpp"

namespace cal = basintwin::calibration;
namespace bc = basintwin::cases;
using nlohmann::json;

namespace {

std::filesystem::path source_dir() {
  const char* s = std::getenv("BASINTWIN_SOURCE_DIR");
  return s ? std::filesystem::path(s) : std::filesystem::current_path();
}

// The figures the paper quotes for a pair (sections 7, 9 and 10).
std::map<std::string, double> metrics(const cal::PairAnalysis& a, double focus_amplitude) {
  using P = cal::PairPart;
  std::map<std::string, double> m;
  auto ratio = [&](const char* c, P p) { return a.peak(c, p) / a.peak(c, P::kOdd); };
  m["surge sub/odd"] = ratio("surge", P::kEvenSub);
  m["pitch sub/odd"] = ratio("pitch", P::kEvenSub);
  m["surge super/odd"] = ratio("surge", P::kEvenSuper);
  m["back/front odd tension"] = a.peak("tension.ML3", P::kOdd) / a.peak("tension.ML1", P::kOdd);
  m["front sub/odd tension"] = ratio("tension.ML1", P::kEvenSub);
  for (const auto& s : a.summary) {
    if (s.channel == "surge")
      m["surge free packet/odd"] = s.free_packet.envelope_peak / a.peak("surge", P::kOdd);
    for (const auto& p : s.parts) {
      if (p.part != "even_sub") continue;
      if (s.channel == "tension.ML1") m["front sub tension sign"] = p.peak.value - p.peak.reference;
      if (s.channel == "tension.ML3") m["back sub tension sign"] = p.peak.value - p.peak.reference;
    }
  }
  // Odd front and back tensions: the correlation of the two odd series (-1: opposite phase).
  const auto* f = a.series("tension.ML1", P::kOdd);
  const auto* b = a.series("tension.ML3", P::kOdd);
  double fb = 0, ff = 0, bb = 0;
  for (std::size_t k = 0; k < f->size(); ++k) {
    fb += (*f)[k] * (*b)[k];
    ff += (*f)[k] * (*f)[k];
    bb += (*b)[k] * (*b)[k];
  }
  m["front/back odd tension correlation"] = fb / std::sqrt(ff * bb);
  m["odd surge peak [m]"] = a.peak("surge", P::kOdd);
  m["odd pitch peak [deg]"] = a.peak("pitch", P::kOdd);
  m["surge sub / A^2 [1/m]"] = a.peak("surge", P::kEvenSub) / (focus_amplitude * focus_amplitude);
  m["pitch sub / A^2 [deg/m^2]"] =
      a.peak("pitch", P::kEvenSub) / (focus_amplitude * focus_amplitude);
  m["odd surge / A [-]"] = a.peak("surge", P::kOdd) / focus_amplitude;
  return m;
}

cal::PairAnalysis run_pair(const bc::CaseSpec& crest_case, const json& floater) {
  const auto f = basintwin::floaters::parse_floater(floater, "floater");
  if (!f.ok()) throw std::runtime_error(f.message());
  bc::CaseSpec c = crest_case;
  c.floater = f.value->id;
  c.floater_definition = basintwin::floaters::to_json(*f.value).dump();
  const bc::CaseSpec t = cal::trough_twin(c);
  basintwin::sim::RunOutput a, b;
  std::thread th([&] { b = basintwin::sim::run_case(t); });
  a = basintwin::sim::run_case(c);
  th.join();
  return cal::analyse_pair(cal::table_of(a), cal::table_of(b));
}

TEST(CalibrationShowcase, TetraSubOnTheDecayFactsAndF11PredictsTheHoldOuts) {
  const auto spec_path = source_dir() / "docs/examples/tetrasub-showcase.json";
  std::ifstream in(spec_path);
  ASSERT_TRUE(in) << spec_path;
  const json doc = json::parse(in);
  const auto parsed = cal::parse_calibration_spec(doc, spec_path.parent_path());
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  cal::CalibrateControl control;
  control.on_iteration = [](const cal::IterationRecord& r) {
    std::printf("iteration %d: cost %.6g, step %.3g, %s, %.1f s\n", r.iteration, r.cost,
                r.step_norm, r.step_accepted ? "accepted" : "rejected", r.wall_seconds);
    std::fflush(stdout);
  };
  const auto r = cal::calibrate(*parsed.value, control);
  const char* out_env = std::getenv("BASINTWIN_SHOWCASE_OUT");
  const std::filesystem::path out = out_env ? out_env : "showcase-out";
  cal::write_calibration_outputs(r, out);
  std::printf("%s: %s after %d iterations (%s), cost %.4g -> %.4g, %zu runs, %zu failed, %.0f s\n",
              r.name.c_str(), r.termination.c_str(), r.iterations, r.message.c_str(),
              r.initial_cost, r.final_cost, r.engine_runs, r.failed_evaluations, r.wall_seconds);
  for (const auto& p : r.parameters) {
    std::printf("| `%s` | %.6g | %.6g | %s | [%g, %g]%s |\n", p.path.c_str(), p.initial, p.final,
                p.std_dev ? std::to_string(*p.std_dev).c_str() : "not identifiable", p.lower,
                p.upper, p.at_bound ? " (at bound)" : "");
  }
  for (const auto& t : r.targets) {
    std::printf("| %s | %.4g | %.4g | %.4g |\n", t.name.c_str(), t.measured.value_or(NAN),
                t.before.value_or(NAN), t.after.value_or(NAN));
  }
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
  EXPECT_NE(r.termination, "FAILURE") << r.message;
  EXPECT_LT(r.final_cost, r.initial_cost);
  for (const auto& t : r.targets) {
    ASSERT_TRUE(t.after && t.before && t.measured) << t.name;
    EXPECT_LE(std::abs(*t.after - *t.measured), std::abs(*t.before - *t.measured) + 1e-12)
        << t.name;
    // Section 4.5: pitch damping 5-6 % of critical at all amplitudes.
    if (t.name.rfind("pitch damping", 0) == 0) {
      EXPECT_GE(*t.after, 0.05) << t.name;
      EXPECT_LE(*t.after, 0.06) << t.name;
    }
  }

  // The predictions, without refitting: the built-in beside the calibrated floater.
  const auto& catalog = bc::Catalog::builtin();
  const json base = parsed.value->base_document;
  const json calibrated = r.calibrated_document;
  json predictions = json::object();
  std::string table = "| case | figure | built-in | calibrated |\n|---|---|---|---|\n";
  for (const char* name : {"F11", "F14", "F14s", "m1F11", "m2F11"}) {
    const bc::CaseSpec* c = catalog.find_case(name);
    ASSERT_NE(c, nullptr) << name;
    const auto mb = metrics(run_pair(*c, base), c->wave.focus_amplitude);
    const auto mc = metrics(run_pair(*c, calibrated), c->wave.focus_amplitude);
    for (const auto& [k, v] : mb) {
      predictions[name][k] = {{"built_in", v}, {"calibrated", mc.at(k)}};
      char row[256];
      std::snprintf(row, sizeof row, "| %s | %s | %.4g | %.4g |\n", name, k.c_str(), v, mc.at(k));
      table += row;
    }
    std::printf("%s done\n", name);
    std::fflush(stdout);
  }
  std::printf("%s", table.c_str());
  std::ofstream(out / "predictions.md") << table;
  std::ofstream(out / "predictions.json") << predictions.dump(2) << "\n";
}

}  // namespace
