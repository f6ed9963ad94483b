// `basintwin-server cases`: the catalogue with its derived columns, as a table or JSON.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "engine/cases/catalog.hpp"
#include "engine/cases/derived.hpp"
#include "server/offline/commands.hpp"

namespace basintwin::server {
namespace {

struct CasesOptions {
  std::string output = "table";
  std::string catalog_dir;
};

nlohmann::json case_row_json(const cases::CaseSpec& c) {
  const auto d = cases::derive(c);
  return {{"name", c.name},
          {"family", c.family},
          {"wave_type", cases::to_string(c.wave.type)},
          {"hs_m", c.wave.type == cases::WaveType::kRegular ? c.wave.height : c.wave.hs},
          {"eta_peak_m", d.eta_peak},
          {"tp_s", d.period},
          {"phase_deg", c.wave.phase_deg},
          {"spreading_deg", c.wave.spreading_deg},
          {"kp_deep_rad_per_m", d.kp_deep},
          {"kp_finite_rad_per_m", d.kp_finite},
          {"kp_eta_peak", d.kp_eta_peak},
          {"kp_h", d.kp_h},
          {"steepness", d.steepness},
          {"steepness_finite", d.steepness_finite},
          {"generation", cases::to_string(c.wave.generation)},
          {"second_order", c.wave.second_order},
          {"description", c.description},
          {"spec", cases::to_json(c)}};
}

void print_table(const cases::Catalog& catalog) {
  std::printf("%-8s %-6s %-8s %6s %7s %6s %5s %5s %7s %7s %7s %6s %6s %-6s\n", "case", "family",
              "type", "Hs[m]", "eta[m]", "Tp[s]", "phase", "sigma", "kp[1/m]", "kp_fd", "kp*eta",
              "kp*h", "Hs/Lp", "gen");
  for (const auto& c : catalog.cases()) {
    const auto d = cases::derive(c);
    const double hs = c.wave.type == cases::WaveType::kRegular ? c.wave.height : c.wave.hs;
    std::printf(
        "%-8s %-6s %-8s %6.3f %7.3f %6.3f %5.0f %5.0f %7.4f %7.4f %7.4f %6.3f %5.2f%% %-6s\n",
        c.name.c_str(), c.family.c_str(), cases::to_string(c.wave.type).c_str(), hs, d.eta_peak,
        d.period, c.wave.phase_deg, c.wave.spreading_deg, d.kp_deep, d.kp_finite, d.kp_eta_peak,
        d.kp_h, 100.0 * d.steepness, std::string(cases::to_string(c.wave.generation)).c_str());
  }
  std::printf(
      "kp: deep water (2 pi/Tp)^2/g as the paper's Table 2; kp_fd: finite depth; "
      "kp*eta, kp*h and Hs/Lp use the deep-water kp.\n");
}

}  // namespace

void register_cases_command(CLI::App& app) {
  auto options = std::make_shared<CasesOptions>();
  auto* cmd = app.add_subcommand("cases", "List the case catalogue with its derived columns");
  cmd->footer(
      "Examples:\n"
      "  basintwin-server cases\n"
      "  basintwin-server cases --output json\n"
      "  basintwin-server cases --catalog-dir my-cases   # adds my-cases/{basins,cases}/*.json");
  cmd->add_option("--output", options->output, "Output format")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  cmd->add_option("--catalog-dir", options->catalog_dir,
                  "Directory with extra basins/*.json and cases/*.json");
  cmd->callback([options] {
    const cases::Catalog catalog = options->catalog_dir.empty()
                                       ? cases::Catalog::builtin()
                                       : cases::Catalog::with_directory(options->catalog_dir);
    if (options->output == "json") {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& c : catalog.cases()) rows.push_back(case_row_json(c));
      std::cout << rows.dump(2) << "\n";
    } else {
      print_table(catalog);
    }
  });
}

}  // namespace basintwin::server
