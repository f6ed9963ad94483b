// Internal: the frequency bin grid of a set of components and the table of bound
// second-order pair kernels, indexed by (frequency of n, frequency of m, |theta_n - theta_m|)
// so that a directional sea of n_f frequencies and n_d directions needs n_f^2 (2 n_d - 1) / 2
// kernels, not (n_f n_d)^2 / 2.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "engine/waves/basin.hpp"
#include "engine/waves/large_table.hpp"
#include "engine/waves/linear_component.hpp"
#include "engine/waves/second_order.hpp"

namespace basintwin::waves::detail {

// Components sorted by frequency and the integer bins f = bin * df of each.
struct FrequencyGrid {
  double df_hz = 0.0;
  std::vector<int> bins;  // per component
  int max_bin = 0;
};

// Throws std::invalid_argument when the frequencies are not integer multiples (to 1e-9
// relative) of one step (the smallest positive frequency difference, or the lowest
// frequency if smaller).
FrequencyGrid frequency_grid(const std::vector<LinearComponent>& components);

class PairTable {
 public:
  // components sorted by omega (non-decreasing); bins from frequency_grid.
  PairTable(const std::vector<LinearComponent>& components, const std::vector<int>& bins,
            double depth, double g);

  // Kernel of the pair (n, m), n <= m in the sorted order (m of the higher or equal
  // frequency); n == m is the component with itself.
  const BoundPairKernel& kernel(int n, int m) const {
    if (n == m) return self_[freq_[n]];
    return table_[index(freq_[n], freq_[m]) * n_delta_ + delta_[dir_[n] * n_dir_ + dir_[m]]];
  }
  int frequency_index(int n) const { return freq_[n]; }
  int n_frequencies() const { return n_freq_; }
  // All kernel entries (for per-point depth factors): entry(n, m) = entries()[entry_index].
  int entry_index(int n, int m) const {
    if (n == m) return static_cast<int>(table_.size()) + freq_[n];
    return index(freq_[n], freq_[m]) * n_delta_ + delta_[dir_[n] * n_dir_ + dir_[m]];
  }
  std::size_t n_entries() const { return table_.size() + self_.size(); }
  const BoundPairKernel& entry(std::size_t i) const {
    return i < table_.size() ? table_[i] : self_[i - table_.size()];
  }
  // The (frequency, direction) grid behind the table: the direction index of a component, the
  // number of distinct directions and |direction differences|, the delta index of two
  // direction indices, and the entry of (frequency fa <= fb, delta q) or of a frequency with
  // itself (self_entry).
  int direction_index(int n) const { return dir_[n]; }
  int n_directions() const { return n_dir_; }
  int n_deltas() const { return n_delta_; }
  int delta_index(int da, int db) const { return delta_[da * n_dir_ + db]; }
  int pair_entry(int fa, int fb, int q) const { return index(fa, fb) * n_delta_ + q; }
  int self_entry(int f) const { return static_cast<int>(table_.size()) + f; }

 private:
  int index(int fa, int fb) const { return fa * n_freq_ - fa * (fa - 1) / 2 + (fb - fa); }

  int n_freq_ = 0, n_dir_ = 0, n_delta_ = 0;
  std::vector<int> freq_, dir_;  // per component
  std::vector<int> delta_;       // n_dir x n_dir -> delta index
  std::vector<BoundPairKernel, LargeTableAllocator<BoundPairKernel>> table_;
  std::vector<BoundPairKernel> self_;  // per frequency
};

// How the pair free waves of one frequency bin are combined (docs/waves.md, "Spurious free
// waves: the direction lattice").
enum class FreeWaveMerge {
  // Only waves of equal bin and transverse wave number are merged; nothing is dropped. One
  // wave per distinct (bin, K_y): millions in a spread sea. The reference for the tests.
  kExact,
  // Each pair wave is spread by Lagrange interpolation in its direction onto a uniform lattice
  // of directions of its bin (kLatticePoints nodes, spacing from the error bound over the
  // basin), then the smallest lattice waves are truncated (bounded). The default.
  kLattice,
};

// What the merge did and its error bounds (elevation; see docs/waves.md for the kinematics).
struct FreeWaveStats {
  std::size_t pair_waves = 0;        // propagating pair waves before merging
  std::size_t lattice_waves = 0;     // of them spread onto a lattice (the others kept exact)
  double pair_amplitude_sum = 0.0;   // sum of |a| over the pair waves [m]
  double interpolation_bound = 0.0;  // bound on |merged - exact| anywhere in the basin [m]
  double truncation_bound = 0.0;     // sum of the dropped amplitudes [m]
};

// Spurious free waves (see second_order.hpp) for components sorted by omega with a table. The
// lattice bound holds for 0 <= x <= basin.length, 0 <= y <= basin.width.
std::vector<LinearComponent> spurious_free_waves(const std::vector<LinearComponent>& components,
                                                 const FrequencyGrid& grid, const PairTable& table,
                                                 const Basin& basin, double g,
                                                 FreeWaveMerge merge = FreeWaveMerge::kLattice,
                                                 FreeWaveStats* stats = nullptr);

// The lattice merge: p = kLatticePoints nodes per wave, relative phase-function error
// kLatticeTolerance; the direction spacing of a bin of wave number K over a region of radius R
// about its centre (Lagrange remainder with the Touchard bound on the derivatives of
// e^{i K r cos(theta - alpha)} times cos or sin theta, z = K R + 1).
inline constexpr int kLatticePoints = 10;
inline constexpr double kLatticeTolerance = 1e-5;
double lattice_spacing(double wave_number, double radius);

// Depth profiles cosh(k (z + h)) / cosh(k h) and sinh(k (z + h)) / cosh(k h), overflow-free
// for z <= 0 (and moderate z > 0).
double cosh_profile(double k, double z, double depth);
double sinh_profile(double k, double z, double depth);

// integral_0^h cosh(a s) cosh(b s) ds / (cosh(a h) cosh(b h)), closed form (a, b >= 0).
double cosh_cosh_integral(double a, double b, double depth);

// The flap's paddle integrals of a component of wave number k and a free wave of wave number
// K (both > 0) over the flap above its hinge, s = z + h from l = hinge_height to h = depth,
// d = h - l: J1 = integral ((s - l) / d) C_k C_K ds and J2 = integral (1 / d) S_k C_K ds
// (C, S the cosh and sinh profiles at z = s - h), in closed form (the sums of exponentials
// integrated exactly; within 1e-15 of a long-double quadrature).
std::pair<double, double> paddle_integrals(double k, double big_k, double depth,
                                           double hinge_height);

}  // namespace basintwin::waves::detail
