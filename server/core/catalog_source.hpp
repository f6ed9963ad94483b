// The case catalogue as the core's port: what the CaseCatalog service and the HTTP gateway's
// /api/v1/cases serve. The shipped binary's source is the engine's catalogue
// (EngineCatalogSource in server/bridge); the transports turn these records into
// basintwin.v1 messages (server/api/convert.hpp).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "server/core/errors.hpp"

namespace basintwin::server {

// One catalogue row: a case's inputs and its derived columns (units in the names).
struct CaseSummary {
  std::string name;
  std::string family;
  // "focused", "regular" or "still".
  std::string wave_type;
  // Significant wave height Hs [m] (regular waves: the wave height).
  double hs_m = 0.0;
  // Linear focus amplitude eta_peak [m] (regular waves: the amplitude).
  double eta_peak_m = 0.0;
  // Peak period Tp [s] (regular waves: the period).
  double tp_s = 0.0;
  double phase_deg = 0.0;
  double spreading_deg = 0.0;
  // Deep-water and finite-depth peak wave numbers [rad/m].
  double kp_deep_rad_per_m = 0.0;
  double kp_finite_rad_per_m = 0.0;
  // kp * eta_peak and kp * h with the deep-water kp [-].
  double kp_eta_peak = 0.0;
  double kp_h = 0.0;
  // Hs / Lp with the finite-depth peak wavelength [-].
  double steepness = 0.0;
  double depth_m = 0.0;
  // Focus time t0 [s] (0 for other wave types).
  double focus_time_s = 0.0;
};

// A catalogue case: its row, its canonical spec (every default explicit) and the spec as
// the catalogue's file writes it (only the fields the catalogue fixes).
struct CatalogCase {
  CaseSummary summary;
  std::string spec_json;
  std::string explicit_spec_json;
};

// A user case as the server would run it.
struct ValidatedCase {
  std::string canonical_spec_json;
  std::string case_name;
  CaseSummary summary;
};

class CatalogSource {
 public:
  virtual ~CatalogSource() = default;
  // Every catalogue case, in catalogue order.
  virtual std::vector<CaseSummary> list() const = 0;
  // One case; nullopt when the name is unknown.
  virtual std::optional<CatalogCase> get(const std::string& name) const = 0;
  // Known names, for the NOT_FOUND message.
  virtual std::string names() const = 0;
  // Validates a user case with the engine's case rules. Throws ServiceError
  // (kInvalidArgument) whose message names every bad field and whose field() is the first.
  virtual ValidatedCase validate(const std::string& spec_json) const = 0;
};

// GetCase's NOT_FOUND for an unknown name, shared by both transports.
ServiceError unknown_case(const CatalogSource& source, const std::string& name);

}  // namespace basintwin::server
