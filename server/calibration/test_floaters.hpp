// Test floaters and cases for the calibration tests (unit and integration): a vertical spar
// D 0.4 m, draft 0.8 m, with a heave plate D 0.8 m at its bottom and no lines (the spar of
// engine/sim/floater_run_test.cpp, written as a JSON definition), and short decay cases at a
// coarse output rate so that a fit of a few parameters takes seconds.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace basintwin::calibration::testing {

// plate_cd: the plate's axial drag coefficient; b_heave, b_pitch: linear damping [N s/m,
// N m s/rad] at the reference point; cog_z [m]. second_plate: a copy of the plate at the same
// place (the two plates' coefficients then only act through their sum).
inline nlohmann::json spar(double plate_cd = 4.0, double b_heave = 40.0, double b_pitch = 10.0,
                           double cog_z = -0.7, bool second_plate = false) {
  const double mass = 1000.0 * 0.25 * 3.14159265358979323846 * 0.16 * 0.8;  // draft 0.8 m
  nlohmann::json plate{{"name", "plate"},  {"center", {0.0, 0.0, -0.8}}, {"diameter", 0.8},
                       {"thickness", 0.0}, {"axial_cd", plate_cd},       {"axial_ca", 1.0}};
  nlohmann::json plates = nlohmann::json::array({plate});
  if (second_plate) {
    plate["name"] = "plate copy";
    plates.push_back(plate);
  }
  return {{"id", "test-spar"},
          {"description", "vertical spar with a heave plate (calibration tests)"},
          {"source", "engine/sim/floater_run_test.cpp spar()"},
          {"mass", {{"mass", mass}, {"cog", {0.0, 0.0, cog_z}}, {"inertia", {30.0, 30.0, 2.0}}}},
          {"reference_point", {0.0, 0.0, 0.2}},
          {"damping", {{"linear", {0.0, 0.0, b_heave, 0.0, b_pitch, 0.0}}}},
          {"members",
           {{{"name", "hull"},
             {"a", {0.0, 0.0, -0.8}},
             {"b", {0.0, 0.0, 0.5}},
             {"diameter", 0.4},
             {"cd", 0.0}}}},
          {"heave_plates", plates}};
}

// A still-water decay case: released from `offset` (e.g. {"heave": 0.08}) at t = 0.
inline nlohmann::json decay_case(const std::string& name, const nlohmann::json& offset,
                                 double duration = 20.0, double rate_hz = 10.0) {
  return {{"name", name},         {"wave", {{"type", "still"}}}, {"gauges", {"WG9"}},
          {"duration", duration}, {"output_rate_hz", rate_hz},   {"initial_offset", offset}};
}

// A focused group with F11's spectrum (the paper's Table 2) at a quarter of its focus amplitude
// (the unmoored spar pitches past 35 deg at F11's 0.196 m), focused on the floater at half the
// duration; a pair target runs it and its trough twin.
inline nlohmann::json focused_case(const std::string& name, double duration = 30.0,
                                   double rate_hz = 10.0, double focus_amplitude = 0.05) {
  return {{"name", name},
          {"wave",
           {{"type", "focused"},
            {"hs", 0.165},
            {"tp", 2.024},
            {"focus_amplitude", focus_amplitude},
            {"focus_time", duration / 2}}},
          {"gauges", {"WG9"}},
          {"duration", duration},
          {"output_rate_hz", rate_hz}};
}

struct RecoveryTruth {
  double plate_cd = 5.0, b_heave = 50.0, b_pitch = 13.0, cog_z = -0.72;
};

// The synthetic recovery study (calibration_fit_test, calibration_bench): four parameters of
// the spar perturbed (RecoveryTruth), measured by heave decays from 80 and 30 mm and a pitch
// decay from 5 deg with Gaussian noise; the fit starts from spar()'s values.
inline nlohmann::json recovery_spec(double duration, double rate_hz, double noise_heave,
                                    double noise_pitch, int threads = 0) {
  using nlohmann::json;
  const RecoveryTruth t;
  const json truth = spar(t.plate_cd, t.b_heave, t.b_pitch, t.cog_z);
  return {
      {"name", "synthetic recovery"},
      {"floater", spar()},  // the unperturbed values: 4, 40, 10, -0.7
      {"parameters",
       {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 0.5}, {"upper", 20.0}},
        {{"path", "damping.linear[2]"}, {"lower", 0.0}, {"upper", 500.0}, {"scale", 40.0}},
        {{"path", "damping.linear[4]"}, {"lower", 0.0}, {"upper", 100.0}, {"scale", 10.0}},
        {{"path", "mass.cog[2]"}, {"lower", -0.78}, {"upper", -0.6}, {"scale", 0.1}}}},
      {"solver", {{"threads", threads}}},
      {"targets",
       {{{"name", "heave decay"},
         {"type", "record"},
         {"case", decay_case("heave-decay", {{"heave", 0.08}}, duration, rate_hz)},
         {"channels", {"heave"}},
         {"uncertainty", noise_heave},
         {"measured", {{"simulate", truth}, {"noise", {{"std", noise_heave}, {"seed", 11}}}}}},
        {{"name", "small heave decay"},
         {"type", "record"},
         {"case", decay_case("small-heave-decay", {{"heave", 0.03}}, duration, rate_hz)},
         {"channels", {"heave"}},
         {"uncertainty", noise_heave},
         {"measured", {{"simulate", truth}, {"noise", {{"std", noise_heave}, {"seed", 13}}}}}},
        {{"name", "pitch decay"},
         {"type", "record"},
         {"case", decay_case("pitch-decay", {{"pitch_deg", 5.0}}, duration, rate_hz)},
         {"channels", {"pitch"}},
         {"uncertainty", noise_pitch},
         {"measured", {{"simulate", truth}, {"noise", {{"std", noise_pitch}, {"seed", 12}}}}}}}}};
}

}  // namespace basintwin::calibration::testing
