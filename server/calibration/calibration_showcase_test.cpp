// The calibrated TetraSub showcase (docs/calibration.md, "Showcase"; label soak, so the default
// test run skips it; about 15 to 30 minutes on 2 cores). It fits docs/examples/
// tetrasub-showcase.json (the built-in tetrasub-1to40 on the paper's pitch decay damping and
// its F11 findings, Aliyar et al. 2024 sections 4.5, 7 and 9), writes the fit's outputs to
// $BASINTWIN_SHOWCASE_OUT (default: showcase-out in the working directory), then runs F11,
// F14, F14s, m1F11 and m2F11 as crest/trough pairs (60 s at 200 Hz, trough = phase + 180 deg)
// with the built-in and with the calibrated floater, without refitting, and prints the table
// of the docs (and writes it as predictions.md and predictions.json).
//
// What it asserts is about the fit only: it ends without FAILURE, lowers the cost, and leaves
// every target within two of its uncertainties of the paper's value (section 4.5's pitch
// damping, sections 7 and 9's F11 ratios). The hold-out predictions (F14, F14s, m1F11, m2F11)
// are reported, not asserted: how well they agree is the finding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "engine/analysis/decay.hpp"
#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/run.hpp"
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
    // | path | start | fitted | std_dev | bounds |
    std::printf("| `%s` | %.6g | %.6g | %s | [%g, %g]%s |\n", p.path.c_str(), p.initial, p.final,
                p.std_dev ? std::to_string(*p.std_dev).c_str() : "not identifiable", p.lower,
                p.upper, p.at_bound ? " (at bound)" : "");
  }
  for (const auto& t : r.targets) {
    // | target | paper | built-in | calibrated |
    std::printf("| %s | %.4g | %.4g | %.4g |\n", t.name.c_str(), t.measured.value_or(NAN),
                t.before.value_or(NAN), t.after.value_or(NAN));
  }
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
  EXPECT_NE(r.termination, "FAILURE") << r.message;
  EXPECT_LT(r.final_cost, r.initial_cost);
  // Every target within two of its uncertainties of the paper's value after the fit (the fit
  // is a compromise between them: a single target may move away from its value while the
  // others come closer). The pitch damping's uncertainty is 0.005, so 4.5-6.5 % at both
  // amplitudes: the paper's "approximately 5 % to 6 % for most amplitudes ... with
  // appreciable scatter".
  for (std::size_t k = 0; k < r.targets.size(); ++k) {
    const auto& t = r.targets[k];
    ASSERT_TRUE(t.after && t.before && t.measured) << t.name;
    EXPECT_LE(std::abs(*t.after - *t.measured), 2.0 * parsed.value->targets[k].uncertainty)
        << t.name << ": " << *t.after << " against " << *t.measured;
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

// The decays of the built-in and of the calibrated floater (written to the output folder by
// the test above; run after it, or alone on an earlier output): natural periods and damping
// ratios of surge, heave and pitch, for the docs' table. Printed, and asserted only as the fit
// asserts: the pitch damping within 4.5-6.5 % (section 4.5's 5-6 %, one target uncertainty).
TEST(CalibrationShowcase, DecaysOfTheBuiltInAndTheCalibratedFloater) {
  const char* out_env = std::getenv("BASINTWIN_SHOWCASE_OUT");
  const std::filesystem::path out = out_env ? out_env : "showcase-out";
  std::ifstream in(out / "tetrasub-1to40-cal.json");
  if (!in) GTEST_SKIP() << "no calibrated floater in " << out;
  const json calibrated = json::parse(in);
  const json base = json::parse(*basintwin::floaters::builtin_floater_text("tetrasub-1to40"));
  struct Decay {
    const char* dof;
    json offset;
    double duration;  // the pitch decays as the fit's targets: 30 s at 20 Hz
  };
  const Decay decays[] = {{"surge", {{"surge", 0.1}}, 60.0},
                          {"heave", {{"heave", 0.02}}, 30.0},
                          {"pitch", {{"pitch_deg", 1.5}}, 30.0},
                          {"pitch", {{"pitch_deg", 4.0}}, 30.0}};
  const auto& catalog = bc::Catalog::builtin();
  std::printf(
      "| decay | offset | built-in period | calibrated period | built-in zeta | "
      "calibrated zeta |\n|---|---|---|---|---|---|\n");
  for (const auto& d : decays) {
    double period[2], zeta[2];
    int k = 0;
    for (const json* f : {&base, &calibrated}) {
      json c{{"name", "decay"},        {"wave", {{"type", "still"}}}, {"gauges", {"WG9"}},
             {"duration", d.duration}, {"output_rate_hz", 20.0},      {"initial_offset", d.offset},
             {"floater", *f}};
      const auto parsed = catalog.parse(c.dump());
      ASSERT_TRUE(parsed.ok()) << parsed.message();
      const auto run = basintwin::sim::run_case(*parsed.value);
      basintwin::analysis::DecayOptions o;
      o.equilibrium = 0.0;
      const auto r = basintwin::analysis::analyse_decay(*run.find(d.dof), run.dt, o);
      ASSERT_TRUE(r.ok) << d.dof << ": " << r.message;
      period[k] = r.natural_period;
      zeta[k] = r.mean_damping_ratio;
      ++k;
    }
    std::printf("| %s | %s, %g s | %.3f s | %.3f s | %.2f %% | %.2f %% |\n", d.dof,
                d.offset.dump().c_str(), d.duration, period[0], period[1], 100 * zeta[0],
                100 * zeta[1]);
    if (std::string(d.dof) == "pitch") {
      EXPECT_GE(zeta[1], 0.045);
      EXPECT_LE(zeta[1], 0.065);
    }
  }
}

}  // namespace
