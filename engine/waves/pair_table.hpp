// Internal: the frequency bin grid of a set of components and the table of bound
// second-order pair kernels, indexed by (frequency of n, frequency of m, |theta_n - theta_m|)
// so that a directional sea of n_f frequencies and n_d directions needs n_f^2 (2 n_d - 1) / 2
// kernels, not (n_f n_d)^2 / 2.
#pragma once

#include <vector>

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

 private:
  int index(int fa, int fb) const { return fa * n_freq_ - fa * (fa - 1) / 2 + (fb - fa); }

  int n_freq_ = 0, n_dir_ = 0, n_delta_ = 0;
  std::vector<int> freq_, dir_;  // per component
  std::vector<int> delta_;       // n_dir x n_dir -> delta index
  std::vector<BoundPairKernel> table_;
  std::vector<BoundPairKernel> self_;  // per frequency
};

// Spurious free waves (see second_order.hpp) for components sorted by omega with a table.
std::vector<LinearComponent> spurious_free_waves(const std::vector<LinearComponent>& components,
                                                 const FrequencyGrid& grid, const PairTable& table,
                                                 double depth, double hinge_height, double g);

// Depth profiles cosh(k (z + h)) / cosh(k h) and sinh(k (z + h)) / cosh(k h), overflow-free
// for z <= 0 (and moderate z > 0).
double cosh_profile(double k, double z, double depth);
double sinh_profile(double k, double z, double depth);

// integral_0^h cosh(a s) cosh(b s) ds / (cosh(a h) cosh(b h)), closed form (a, b >= 0).
double cosh_cosh_integral(double a, double b, double depth);

}  // namespace basintwin::waves::detail
