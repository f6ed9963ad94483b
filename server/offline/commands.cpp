#include "server/offline/commands.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "server/offline/decompose_command.hpp"

namespace basintwin::server {

std::string read_spec_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("--spec: cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

cases::CaseSpec parse_spec_file(const cases::Catalog& catalog, const std::string& path,
                                const std::string& text) {
  const std::string base = std::filesystem::path(path).parent_path().string();
  auto parsed = catalog.parse(text, cases::files_relative_to(base.empty() ? "." : base));
  if (!parsed.ok()) throw std::runtime_error(path + ":\n" + parsed.message());
  return *parsed.value;
}

cases::CaseSpec catalogue_case(const cases::Catalog& catalog, const std::string& name) {
  const cases::CaseSpec* found = catalog.find_case(name);
  if (found == nullptr) {
    throw std::runtime_error("--case " + name +
                             " is not in the catalogue; known cases: " + catalog.case_names());
  }
  return *found;
}

void register_offline_commands(CLI::App& app) {
  // Offline subcommands register here as they land (one line each).
  register_cases_command(app);
  register_simulate_command(app);
  register_decompose_command(app);
  register_mooring_stiffness_command(app);
  register_calibrate_command(app);
  register_tank_command(app);
}

}  // namespace basintwin::server
