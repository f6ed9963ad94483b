// `basintwin-server calibrate --spec CAL.json --out DIR`: fits a floater's uncertain
// parameters to measured records and features offline (server/calibration,
// docs/calibration.md) and writes result.json, history.csv and the calibrated floater to DIR.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "server/calibration/calibrate.hpp"
#include "server/calibration/spec.hpp"
#include "server/offline/commands.hpp"

namespace basintwin::server {
namespace {

struct CalibrateOptions {
  std::string spec_file;
  std::string out_dir;
  int threads = -1;
  bool quiet = false;
};

}  // namespace

void register_calibrate_command(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate", "Fit a floater's uncertain parameters to measured records and features (Ceres)");
  cmd->footer(
      "Example:\n"
      "  basintwin-server calibrate --spec spar-cal.json --out cal-out\n"
      "The spec (docs/calibration.md) names a base floater, the free parameters (paths into its\n"
      "definition, with bounds, scale and initial value) and the targets (records, crest/trough\n"
      "pairs and their decomposition parts, decay features, peak ratios). DIR receives "
      "result.json, history.csv (one row per iteration) and the\n"
      "calibrated floater definition <id>.json, which a case can use inline as \"floater\".");
  cmd->add_option("--spec", o->spec_file, "The calibration spec (JSON)")->required();
  cmd->add_option("--out", o->out_dir, "Output folder (created)")->required();
  cmd->add_option("--threads", o->threads,
                  "Engine runs in parallel (default: the spec's, else the cores)")
      ->check(CLI::Range(0, 256));
  cmd->add_flag("--quiet", o->quiet, "No progress lines");
  cmd->callback([o] {
    std::ifstream in(o->spec_file, std::ios::binary);
    if (!in) throw std::runtime_error("--spec: cannot read " + o->spec_file);
    std::ostringstream text;
    text << in.rdbuf();
    const auto doc = nlohmann::json::parse(text.str(), nullptr, false);
    if (doc.is_discarded()) throw std::runtime_error(o->spec_file + ": not valid JSON");
    std::filesystem::path base = std::filesystem::path(o->spec_file).parent_path();
    if (base.empty()) base = ".";
    auto parsed = calibration::parse_calibration_spec(doc, base);
    if (!parsed.ok()) throw std::runtime_error(o->spec_file + ":\n" + parsed.message());
    calibration::CalibrationSpec spec = std::move(*parsed.value);
    if (o->threads >= 0) spec.solver.threads = o->threads;
    calibration::CalibrateControl control;
    if (!o->quiet) {
      std::printf("calibrating %s: %zu parameters, %zu targets, %zu cases\n", spec.base.id.c_str(),
                  spec.parameters.size(), spec.targets.size(), spec.cases.size());
      std::fflush(stdout);
      control.on_iteration = [](const calibration::IterationRecord& r) {
        std::printf("iteration %3d  cost %.6e  |gradient| %.3e  step %.3e%s  %.1f s\n", r.iteration,
                    r.cost, r.gradient_max_norm, r.step_norm, r.step_accepted ? "" : " (rejected)",
                    r.wall_seconds);
        std::fflush(stdout);
      };
    }
    const auto result = calibration::calibrate(spec, control);
    calibration::write_calibration_outputs(result, o->out_dir);
    if (!o->quiet) {
      std::printf(
          "%s after %d iterations: %s\ncost %.6e -> %.6e, %zu engine runs on %d threads, %.1f s\n",
          result.termination.c_str(), result.iterations, result.message.c_str(),
          result.initial_cost, result.final_cost, result.engine_runs, result.threads,
          result.wall_seconds);
      for (const auto& p : result.parameters) {
        if (p.std_dev)
          std::printf("  %-40s %.6g -> %.6g +- %.3g\n", p.path.c_str(), p.initial, p.final,
                      *p.std_dev);
        else
          std::printf("  %-40s %.6g -> %.6g (not identifiable)\n", p.path.c_str(), p.initial,
                      p.final);
      }
      for (const auto& t : result.targets) {
        if (t.measured)
          std::printf("  target %-36s %.6g -> %.6g (measured %.6g)\n", t.name.c_str(),
                      t.before.value_or(NAN), t.after.value_or(NAN), *t.measured);
        else
          std::printf("  target %-36s rms %.4g -> %.4g\n", t.name.c_str(), t.rms_before,
                      t.rms_after);
      }
      for (const auto& w : result.warnings) std::printf("warning: %s\n", w.c_str());
      std::printf("wrote %s/result.json, history.csv, %s.json\n", o->out_dir.c_str(),
                  result.calibrated_id.c_str());
    }
  });
}

}  // namespace basintwin::server
