// The server's CalibrationEngine (server/core/calibrations.hpp) over server/calibration:
// specs read with the stored runs and the server's floaters as their sources, fitted with
// Ceres over engine runs (calibration::calibrate), and the server's floater registry
// (serve --floaters DIR and DATA_DIR/floaters, where fitted floaters are saved).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "server/calibration/floater_folder.hpp"
#include "server/core/calibrations.hpp"

namespace basintwin::server {

class FitEngine final : public CalibrationEngine {
 public:
  // Reads both floater folders (floaters_dir: none when empty); throws std::runtime_error as
  // calibration::FloaterRegistry does.
  FitEngine(const std::filesystem::path& floaters_dir, const std::filesystem::path& saved_dir);

  CalibrationSummary check(const std::string& spec_json,
                           const StoredRecords& records) const override;
  CalibrationOutput run(const std::string& spec_json, const StoredRecords& records,
                        const CalibrationJob& job) override;
  std::optional<std::string> floater_definition(const std::string& id) const override;
  std::string floater_taken(const std::string& id) const override;
  void save_floater(const std::string& id, const nlohmann::json& definition) override;

  const calibration::FloaterRegistry& registry() const { return registry_; }

 private:
  calibration::FloaterRegistry registry_;
};

}  // namespace basintwin::server
