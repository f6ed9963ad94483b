// A case: the basin, the wave, what to record and for how long. The same schema serves the
// paper's catalogue and user-defined cases (docs/cases.md). Units are SI at model scale;
// angles in degrees as in the case files.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/waves/generation.hpp"

namespace basintwin::cases {

// A wave gauge of the basin. A gauge without a published position (the paper's WG5) is
// kept with present = false so that numbering stays that of the paper.
struct Gauge {
  std::string name;     // channel suffix: the gauge records eta.<name>
  double x = 0.0;       // distance from the wavemaker [m]
  double y = 0.0;       // distance along the wavemaker from the side wall [m]
  bool present = true;  // false: listed in the source without a position
};

struct BasinSpec {
  std::string id;             // catalogue id, e.g. "dhi-deep-water-basin"
  std::string description;    // free text, with the source of the numbers
  double width = 0.0;         // along the wavemaker (y) [m]
  double length = 0.0;        // from the wavemaker to the end wall (x) [m]
  double depth = 0.0;         // still water depth h [m]
  double hinge_height = 0.0;  // flap hinge above the bed l [m]; 0 = hinged at the bed
  double beach_length = 0.0;  // absorbing beach at the far end [m]
  double floater_x = 0.0;     // mean position of the floater's tower axis [m]
  double floater_y = 0.0;     // [m]
  std::vector<Gauge> gauges;

  const Gauge* find_gauge(const std::string& name) const;
};

enum class WaveType { kFocused, kRegular, kStill, kComponents };
// How the waves are made and how their kinematics are stretched: the wave model's own types
// and names (engine/waves/generation.hpp: "ideal", "flap", "flap2"; "wheeler", "vertical",
// "extrapolation", "none").
using waves::Generation;
using waves::Stretching;
using waves::to_string;

// One user-given linear wave component (wave type "components", docs/drivers.md): elevation
// amplitude cos(k (x cos(direction) + y sin(direction)) - omega t + phase + psi), phase
// referred to the basin origin x = y = 0 and t = 0, psi the run's phase shift.
struct WaveComponentSpec {
  double omega = 0.0;          // angular frequency [rad/s] (case files may give frequency_hz)
  double amplitude = 0.0;      // [m]
  double direction_deg = 0.0;  // from +x toward +y [deg]
  double phase_deg = 0.0;      // [deg]
};

struct WaveSpec {
  WaveType type = WaveType::kFocused;
  // Focused group (NewWave on a JONSWAP spectrum).
  double hs = 0.0;               // significant wave height Hs [m] (shape of the spectrum)
  double tp = 0.0;               // peak period Tp [s]
  double gamma = 3.3;            // JONSWAP peak enhancement [-]
  double focus_amplitude = 0.0;  // linear focus amplitude A = eta_peak [m]
  double focus_x = 0.0;          // focus point x0 [m]
  double focus_y = 0.0;          // focus point y0 [m]
  double focus_time = 0.0;       // focus time t0 [s]
  double spreading_deg = 0.0;  // wrapped-normal std. deviation sigma_theta [deg]; 0 = long-crested
  int n_directions = 1;        // directions of the spreading discretisation
  double f_min_hz = 0.0;       // lower edge of the component band [Hz]
  double f_max_hz = 0.0;       // upper edge of the component band [Hz]
  int n_frequencies = 0;       // frequency components across the band
  // Regular wave.
  double height = 0.0;         // linear crest-to-trough height H [m]
  double period = 0.0;         // wave period T [s]
  double direction_deg = 0.0;  // propagation direction from +x toward +y [deg]
  // User components (a list, a CSV file or a measured record turned into components by FFT
  // when the case is read; the spec always holds the resolved list).
  std::vector<WaveComponentSpec> components;
  // All types.
  double phase_deg = 0.0;  // phase shift psi of the run [deg]: 0 crest, 180 trough
  Generation generation = Generation::kFlap;
  bool second_order = true;
  Stretching stretching = Stretching::kWheeler;
};

// Initial displacement of the floater from its static equilibrium, released at rest at t = 0
// (decay tests, docs/cases.md): translations of the motion reference point and rotations
// about it (applied as yaw, then pitch, then roll).
struct InitialOffset {
  double surge = 0.0, sway = 0.0, heave = 0.0;            // [m]
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;  // [deg]
  bool any() const {
    return surge != 0.0 || sway != 0.0 || heave != 0.0 || roll_deg != 0.0 || pitch_deg != 0.0 ||
           yaw_deg != 0.0;
  }
};

// How the floater moves (docs/drivers.md). kFree is the coupled run (the body integrates its
// equations of motion); the others impose the motion and report the loads.
enum class DriverMode { kFree, kPrescribed, kFixed, kMooringOnly };
// The pose the prescribed motion (or a fixed body) is measured from: the static equilibrium of
// body and lines (what the basin's tracker zeroes on), or the floater definition's design pose
// at the basin's floater position (a model held by a rig at its drawn draft).
enum class MotionDatum { kEquilibrium, kDesign };
enum class MotionType { kNone, kSinusoid, kTable };

// Prescribed 6-DoF motion of the motion reference point, relative to the datum: translations
// [m] and rotations [deg] (applied as yaw, then pitch, then roll, about the reference point).
struct MotionSpec {
  MotionType type = MotionType::kNone;
  // Sinusoid in one degree of freedom: amplitude * r(t) * sin(2 pi t / period + phase), with
  // the ramp r(t) = (1 - cos(pi t / ramp)) / 2 for t < ramp, 1 after.
  int dof = 0;             // 0 surge, 1 sway, 2 heave, 3 roll, 4 pitch, 5 yaw
  double amplitude = 0.0;  // [m] or [deg]
  double period = 0.0;     // [s]
  double phase_deg = 0.0;  // [deg]
  double ramp = 0.0;       // [s], 0 = none
  // Table: sample times [s] (increasing, covering the run) and the six columns (surge, sway,
  // heave [m], roll, pitch, yaw [deg]), interpolated by natural cubic splines.
  std::vector<double> time;
  std::array<std::vector<double>, 6> values;
};

struct DriverSpec {
  DriverMode mode = DriverMode::kFree;
  MotionDatum datum = MotionDatum::kEquilibrium;
  MotionSpec motion;            // kPrescribed and kMooringOnly
  bool node_positions = false;  // kMooringOnly: also record every line node's position
};

// Which program runs the case (docs/cfd.md). kEngine: this project's second-order engine
// (the default). kOpenFoam: the OpenFOAM numerical wave tank, a separate program (GPL, never
// linked), driven by the engine's own paddle signal; wave-only, unidirectional cases, 2D.
enum class SolverKind { kEngine, kOpenFoam };

struct SolverSpec {
  SolverKind kind = SolverKind::kEngine;
  // The tank's resolution "M<c>H<v>": c cells per peak wavelength, v cells per Hs.
  std::string mesh = "M40H4";
  int dimensions = 2;           // 2: a flume along x; 3: the basin's width (spread seas)
  double aspect = 4.0;          // 3D: the cells' dy / dx, 1..32 (only with dimensions 3)
  int ranks = 1;                // MPI ranks of the solver, 1..64
  std::string flap = "moving";  // "moving" (the method) or "emulated" (the fallback)
  double max_courant = 0.5;     // Courant limit of the adaptive time step, (0, 1]
};

struct CaseSpec {
  std::string name;         // e.g. "F14si"
  std::string family;       // e.g. "F14"; members of a family differ by phase/spreading
  std::string description;  // free text
  std::string source;       // where the numbers come from
  BasinSpec basin;          // resolved (a case file may name a catalogue basin)
  WaveSpec wave;
  double duration = 60.0;              // simulated time [s]
  double output_rate_hz = 200.0;       // output sampling rate [Hz]
  std::vector<std::string> gauges;     // recorded gauges (every present gauge by default)
  std::optional<std::string> floater;  // floater id; none = wave-only run
  // Canonical JSON of an inline floater definition (docs/floater.md); empty when `floater`
  // names a built-in.
  std::string floater_definition;
  InitialOffset initial_offset;  // decay tests; only with a floater
  DriverSpec driver;             // free (the default), prescribed, fixed or mooring_only
  SolverSpec solver;             // the engine (the default) or the OpenFOAM tank
};

std::string to_string(WaveType type);
std::string to_string(DriverMode mode);
std::string to_string(MotionDatum datum);
std::string to_string(SolverKind kind);
// "surge", "sway", "heave", "roll", "pitch", "yaw" for 0..5.
std::string dof_name(int dof);

}  // namespace basintwin::cases
