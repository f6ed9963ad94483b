// `basintwin-server mooring-stiffness`: the static offset test of a case's floater mooring
// (engine/sim/mooring_stiffness.hpp) without a server: the lines' restoring load at a sweep
// of offsets per degree of freedom and the 6x6 stiffness matrix about the equilibrium.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "engine/cases/catalog.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/mooring_stiffness.hpp"
#include "server/offline/commands.hpp"

namespace basintwin::server {
namespace {

struct StiffnessOptions {
  std::string case_name;
  std::string spec_file;
  std::string catalog_dir;
  std::string offsets_m;
  std::string offsets_deg;
  std::string output = "table";
};

const char* kDofs[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};
const char* kLoads[6] = {"Fx", "Fy", "Fz", "Mx", "My", "Mz"};

std::vector<double> parse_list(const std::string& option, const std::string& list) {
  std::vector<double> values;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size()) {
      throw std::runtime_error(option + ": \"" + item +
                               "\" is not a number (a comma-separated list)");
    }
    values.push_back(v);
  }
  if (values.empty()) throw std::runtime_error(option + ": give at least one offset");
  return values;
}

nlohmann::json matrix_json(const body::Matrix6d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 6; ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

void print_matrix(const char* title, const body::Matrix6d& m) {
  std::printf("%s\n%8s", title, "");
  for (const char* d : kDofs) std::printf(" %12s", d);
  std::printf("\n");
  for (int i = 0; i < 6; ++i) {
    std::printf("%8s", kLoads[i]);
    for (int j = 0; j < 6; ++j) std::printf(" %12.5g", m(i, j));
    std::printf("\n");
  }
}

}  // namespace

void register_mooring_stiffness_command(CLI::App& app) {
  auto o = std::make_shared<StiffnessOptions>();
  auto* cmd = app.add_subcommand("mooring-stiffness",
                                 "Static offset test of a case's mooring: restoring load per "
                                 "offset and the 6x6 stiffness matrix");
  cmd->footer(
      "Examples:\n"
      "  basintwin-server mooring-stiffness --case F11\n"
      "  basintwin-server mooring-stiffness --case F11 --offsets -0.05,0,0.05 --offsets-deg -2,0,2 "
      "--output json\n"
      "Offsets move the motion reference point along the basin axes [m] and turn the body about\n"
      "basin axes through it [deg], from the static equilibrium of body and lines; the lines are\n"
      "solved statically at each pose. Loads are the lines' total force [N] and moment about the\n"
      "reference point [N m]; K = -d(load)/d(offset) [N/m, N/rad, N m/m, N m/rad] "
      "(docs/drivers.md).");
  auto* case_opt =
      cmd->add_option("--case", o->case_name, "Catalogue case name (its floater's mooring)");
  auto* spec_opt = cmd->add_option("--spec", o->spec_file, "A case JSON file with a floater");
  case_opt->excludes(spec_opt);
  cmd->add_option("--catalog-dir", o->catalog_dir,
                  "Directory with extra basins/ and cases/ JSON files");
  cmd->add_option(
      "--offsets", o->offsets_m,
      "Translational offsets [m], comma-separated (default -0.05,-0.025,-0.01,0,0.01,0.025,0.05)");
  cmd->add_option("--offsets-deg", o->offsets_deg,
                  "Rotational offsets [deg], comma-separated (default -4,-2,-1,0,1,2,4)");
  cmd->add_option("--output", o->output, "table (default) or json")
      ->check(CLI::IsMember({"table", "json"}));
  cmd->callback([o, case_opt, spec_opt] {
    if (case_opt->count() == 0 && spec_opt->count() == 0)
      throw std::runtime_error("give --case NAME or --spec FILE");
    const cases::Catalog catalog = o->catalog_dir.empty()
                                       ? cases::Catalog::builtin()
                                       : cases::Catalog::with_directory(o->catalog_dir);
    cases::CaseSpec spec;
    if (!o->spec_file.empty()) {
      spec = parse_spec_file(catalog, o->spec_file, read_spec_text(o->spec_file));
    } else {
      spec = catalogue_case(catalog, o->case_name);
    }
    const auto floater = sim::case_floater(spec);
    if (!floater)
      throw std::runtime_error("case " + spec.name + " has no floater: nothing is moored");
    sim::OffsetSweepOptions sweep;
    if (!o->offsets_m.empty()) sweep.offsets_m = parse_list("--offsets", o->offsets_m);
    if (!o->offsets_deg.empty()) sweep.offsets_deg = parse_list("--offsets-deg", o->offsets_deg);
    try {
      sweep.validate();
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("--offsets / --offsets-deg: ") + e.what());
    }
    const sim::MooringStiffness k = sim::mooring_stiffness(spec, *floater, sweep);
    const body::Matrix6d sym = sim::symmetric_stiffness(k);
    const Eigen::Vector3d ref = k.datum.to_basin(floater->body.reference_point);
    if (o->output == "json") {
      nlohmann::json sweep_rows = nlohmann::json::array();
      for (const auto& s : k.sweep) {
        nlohmann::json load = nlohmann::json::object(), restoring = nlohmann::json::object();
        for (int i = 0; i < 6; ++i) {
          load[kLoads[i]] = s.load[i];
          restoring[kLoads[i]] = s.restoring[i];
        }
        sweep_rows.push_back({{"dof", kDofs[s.dof]},
                              {"offset", s.offset},
                              {"unit", s.dof < 3 ? "m" : "deg"},
                              {"load", load},
                              {"restoring", restoring},
                              {"tensions_n", s.tensions}});
      }
      nlohmann::json datum_load = nlohmann::json::object();
      for (int i = 0; i < 6; ++i) datum_load[kLoads[i]] = k.datum_load[i];
      const nlohmann::json doc{{"case", spec.name},
                               {"floater", floater->id},
                               {"reference_point_m", {ref.x(), ref.y(), ref.z()}},
                               {"lines", k.lines},
                               {"pretensions_n", k.pretensions},
                               {"datum_load", datum_load},
                               {"sweep", sweep_rows},
                               {"stiffness", matrix_json(k.stiffness)},
                               {"stiffness_symmetric", matrix_json(sym)}};
      std::cout << doc.dump(2) << "\n";
      return;
    }
    std::printf(
        "mooring of %s in case %s: reference point at (%.4f, %.4f, %.4f) m at equilibrium\n",
        floater->id.c_str(), spec.name.c_str(), ref.x(), ref.y(), ref.z());
    std::printf("pretensions [N]:");
    for (std::size_t i = 0; i < k.lines.size(); ++i)
      std::printf(" %s %.4g", k.lines[i].c_str(), k.pretensions[i]);
    std::printf("\n\nrestoring load (load - equilibrium load) [N, N m]\n%6s %9s", "dof", "offset");
    for (const char* l : kLoads) std::printf(" %11s", l);
    for (const auto& n : k.lines) std::printf(" %11s", ("T." + n).c_str());
    std::printf("\n");
    for (const auto& s : k.sweep) {
      std::printf("%6s %7.4g %s", kDofs[s.dof], s.offset, s.dof < 3 ? "m" : "d");
      for (int i = 0; i < 6; ++i) std::printf(" %11.5g", s.restoring[i]);
      for (double t : s.tensions) std::printf(" %11.5g", t);
      std::printf("\n");
    }
    std::printf("\n");
    print_matrix(
        "stiffness K = -d(load)/d(offset) about the reference point [N/m, N/rad, N m/m, N m/rad]",
        k.stiffness);
    std::printf("\n");
    print_matrix("symmetric part (K less the load-stiffness term [M0]x/2 of the rotations)", sym);
  });
}

}  // namespace basintwin::server
