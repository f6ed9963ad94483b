// The OpenFOAM numerical wave tank as text: a 2D flume of the basin (x from the flap to the
// end wall, z from the bed up through the free surface) or, for spread seas, the 3D basin
// (y across its width, the snake wavemaker's segments each driven by its own signal), its flap
// driven by the engine's own paddle signal, shallow-water absorption and a graded porous beach
// at the far end, one-column gauges at the case's gauge positions (docs/cfd.md).
//
// This module writes files; it links no OpenFOAM and runs nothing. OpenFOAM (GPL) runs as
// separate programs on the files it returns (server/cfd). The dictionaries use only features
// of the standard OpenFOAM v1912 distribution (no compiled or coded extensions).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace basintwin::cfd {

// The tank generator's revision: bump it whenever a change of the files it writes can change
// a tank run's results (it enters a tank run's engine version, so stored tank results of an
// earlier generator are not reused; docs/cfd.md).
inline constexpr int kTankGeneratorRevision = 4;

// A named mesh resolution "M<c>H<v>": c cells per peak wavelength along the waves, v cells
// per significant wave height in the band around the still water level (the paper's
// convergence study names its meshes so: M150H4 is 150 and 4).
struct MeshResolution {
  int cells_per_wavelength = 40;  // [-], 8..1000
  int cells_per_hs = 4;           // [-], 1..64
};
// "M40H4" -> {40, 4}; nullopt unless the text is M<int>H<int> with both in range.
std::optional<MeshResolution> parse_mesh_name(std::string_view name);
std::string mesh_name(const MeshResolution& mesh);
inline constexpr int kMinCellsPerWavelength = 8;
inline constexpr int kMaxCellsPerWavelength = 1000;
inline constexpr int kMinCellsPerHs = 1;
inline constexpr int kMaxCellsPerHs = 64;

// How the flap makes the waves.
enum class FlapMotion {
  // The inlet wall rotates about the hinge (a moving mesh): the method.
  kMoving,
  // A static inlet whose velocity is the flap's, u = dX/dt (z - l) / (h - l) above the
  // hinge: the fallback. It cannot shed the paddle's second-order free waves as a moving
  // flap does (no displacement of the wall, no wetted-area change).
  kEmulated,
};
std::string_view to_string(FlapMotion motion);

struct TankGauge {
  std::string name;  // the channel is eta.<name>
  double x = 0.0;    // distance from the flap's mean position [m]
  double y = 0.0;    // along the wavemaker from the side wall [m] (3D only; 2D ignores it)
};

inline constexpr double kMinAspect = 1.0;
inline constexpr double kMaxAspect = 32.0;

// Everything the tank needs; tank_input (engine/cfd/case_tank.hpp) fills it from a case.
struct TankInput {
  double length = 0.0;           // flap to end wall L [m]
  double depth = 0.0;            // still water depth h [m]
  double hinge_height = 0.0;     // flap hinge above the bed l [m], 0 <= l < h
  double beach_length = 0.0;     // porous beach and graded mesh at the far end [m], < L
  double hs = 0.0;               // significant wave height of the case Hs [m]: vertical cells
  double peak_wavelength = 0.0;  // L_p [m] (finite depth): horizontal cells
  double peak_period = 0.0;      // T_p [s]: largest time step T_p / 100
  MeshResolution mesh;
  std::vector<TankGauge> gauges;
  double duration = 0.0;  // simulated time [s]
  // Paddle stroke at the still water level X(t) [m], positive toward the beach, sampled at
  // stroke_t0 + i stroke_dt (it must cover 0..duration). The tank takes it as it is.
  double stroke_t0 = 0.0;
  double stroke_dt = 0.0;
  std::vector<double> stroke;
  int ranks = 1;  // MPI ranks (decomposePar subdomains), 1..64
  FlapMotion flap = FlapMotion::kMoving;
  double max_courant = 0.5;  // maxCo and maxAlphaCo of the adaptive time step, (0, 1]

  // 2: a flume one cell thick (unidirectional seas); 3: the basin's width in y.
  int dimensions = 2;
  // 3D only. The basin's width W [m] (y from 0 to W, side walls at both ends) and the cells'
  // aspect dy / dx (kMinAspect..kMaxAspect): y has tank_y_cells(input) cells of W / ny.
  double width = 0.0;
  double aspect = 4.0;
  // 3D only: the snake wavemaker. segment_strokes[j] is the stroke at the still water level
  // at y = j W / ny (j = 0..ny, the flap's point columns: the edges of its ny segments, one
  // per y cell), sampled like `stroke` (same t0, dt and count); `stroke` is the centre
  // segment's (the paddle.stroke channel).
  std::vector<std::vector<double>> segment_strokes;
};

// 3D: the number of cells across the width, max(1, round(W / (aspect dx))) with dx the
// working section's cell length; 1 in 2D. It reads only length, beach_length,
// peak_wavelength, mesh, width and aspect (so that segment_strokes can be made for it) and
// throws std::invalid_argument naming one of them when it is out of range.
int tank_y_cells(const TankInput& input);

// Throws std::invalid_argument naming the field, its value and what is allowed.
void validate(const TankInput& input);

// The tank starts from rest. The engine's paddle signal is a sum of periodic components, so at
// t = 0 it is not at zero stroke (-0.48 mm for F14, 0.2 % of the group's largest stroke): a
// flap following it as it is steps by that much in its first time step. The stroke of the
// first `taper` seconds is multiplied by w(t) = (1 - cos(pi t / taper)) / 2, so that the flap
// starts at zero stroke and zero speed; from t = taper on it is the engine's signal
// unchanged. tank_input takes taper = kStartTaperPeriods peak periods, long before a focused
// group (F14's stroke stays below 0.3 % of its largest in the first 2 s).
inline constexpr double kStartTaperPeriods = 1.0;
// stroke[i] is the stroke at t0 + i dt. Throws std::invalid_argument for dt <= 0 or a
// negative or non-finite taper.
void taper_start(std::vector<double>& stroke, double t0, double dt, double taper);

// One mesh direction split into blocks: block b has cells[b] cells from edges[b] to
// edges[b + 1], sizes graded from first[b] to last[b] (blockMesh's expansion ratio is
// last / first).
struct Axis {
  std::vector<double> edges;
  std::vector<int> cells;
  std::vector<double> first, last;
  int total_cells() const;
};

// A gauge as the tank measures it: the water fraction of the one-column cell zones around the
// gauge, interpolated linearly in x (2D: the two columns either side) or bilinearly in x and
// y (3D: the four columns around it).
struct GaugeColumns {
  std::string name;
  double x = 0.0;
  double y = 0.0;
  std::vector<std::string> zones;  // cell zone names (also the function object names)
  std::vector<double> weights;     // elevation = sum weights[c] eta(zones[c]); they sum to 1
};

// The layout the files describe, for the runner and the tests.
struct TankLayout {
  Axis x, z;
  int dimensions = 2;
  int ny = 1;                     // cells across y (1 in 2D)
  double dy = 0.0;                // cell width in y [m] (2D: the slab's thickness, 3 m)
  double width = 0.0;             // y extent of the mesh [m]
  double top = 0.0;               // z of the atmosphere patch [m]
  double depth = 0.0;             // still water depth h [m]
  double dx = 0.0;                // cell length in the working section [m]
  double dz = 0.0;                // cell height in the free-surface band [m]
  double band_half_height = 0.0;  // the uniform band is depth -/+ this [m]
  double max_delta_t = 0.0;       // [s]
  int cells = 0;                  // nx ny nz
  std::vector<GaugeColumns> gauges;
  std::vector<std::string> zones;        // every gauge column zone, once each (sorted)
  std::vector<double> beach_resistance;  // Forchheimer f of the beach zones, flap side first [1/m]
  // Moving flap: the mesh deforms only between the flap and this x [m] (a whole number of
  // working-section cells, about h - l); beyond it the mesh stands still (0: emulated flap).
  double moving_zone_end = 0.0;
  // The directory, relative to the case, that the parallel solver must run in (empty: the
  // case directory). OpenFOAM v1912's point-field timeVaryingMappedFixedValue (the 3D moving
  // flap's displacement) opens its boundary data at "../constant/boundaryData" relative to the
  // process's working directory when it runs in parallel, not relative to the case: from
  // processor0 (with -case ..) that is the case's own constant/.
  std::string solver_subdir;
};

struct TankFile {
  std::string path;  // relative to the case directory, '/' separated
  std::string text;
  bool executable = false;
};

struct Tank {
  TankLayout layout;
  std::vector<TankFile> files;
};

// The case directory: system/, constant/, 0/ and run-tank.sh (the steps to run it by hand).
// Validates first (validate above).
Tank generate_tank(const TankInput& input);

// The layout alone (no file text), for cell counts.
TankLayout tank_layout(const TankInput& input);

// A volFieldValue output file (postProcessing/<zone>/<time>/volFieldValue.dat): rows of
// time and the zone's volume average. Comment lines start with '#'. Throws
// std::invalid_argument naming the line for a row that is not two finite numbers.
struct ZoneHistory {
  std::vector<double> time;
  std::vector<double> value;
};
ZoneHistory parse_volfieldvalue(std::string_view text, std::string_view source);

// The gauge's elevation [m] from its columns' water fractions (`histories` by zone name),
// sampled at t0 + i dt for i < n by linear interpolation in time (a sample before the first
// row takes the first). Throws std::invalid_argument when a history is missing, empty or
// does not reach t0 + (n - 1) dt (the solver stopped early).
std::vector<double> gauge_elevation(const TankLayout& layout, const GaugeColumns& gauge,
                                    const std::map<std::string, ZoneHistory>& histories, double t0,
                                    double dt, std::size_t n);

// The solver's log as it grows: the last "Time = " value and whether it reported a fatal
// error or a collapsed time step.
struct SolverLogState {
  double time = 0.0;       // last simulated time reported [s]
  double delta_t = 0.0;    // last deltaT reported [s]
  bool fatal = false;      // "FOAM FATAL" seen (FOAM FATAL ERROR, FOAM FATAL IO ERROR)
  std::string fatal_text;  // the lines from the first fatal message (up to 2000 characters)
};
// Feeds complete lines of solver output (the text may end mid-line: the rest is kept for the
// next call).
class SolverLogScanner {
 public:
  void feed(std::string_view text);
  const SolverLogState& state() const { return state_; }

 private:
  void line(std::string_view l);
  std::string partial_;
  SolverLogState state_;
  int fatal_lines_ = 0;
};

}  // namespace basintwin::cfd
