// The wave field of a run: linear components (first order), their second-order bound waves
// and, in `flap` generation, the spurious free waves of the first-order paddle; kinematics
// with the chosen stretching. See docs/waves.md for the physics and what is neglected.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <cstddef>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "engine/waves/basin.hpp"
#include "engine/waves/generation.hpp"
#include "engine/waves/kinematics.hpp"
#include "engine/waves/linear_component.hpp"

namespace basintwin::waves {

namespace detail {
struct FirstOrderCells;  // simd_kernels.hpp
}  // namespace detail

struct WaveModelOptions {
  // Second-order bound waves (and, in kFlap, spurious free waves). Off: linear field only.
  bool second_order = true;
  Generation generation = Generation::kFlap;
  Stretching stretching = Stretching::kWheeler;
  // Water density rho [kg/m^3] for the dynamic pressure; fresh water in the basin. (0, 2000].
  double water_density = 1000.0;
  // Gravity g [m/s^2].
  double gravity = 9.81;
  // Moving points: the second-order part at a query point is taken from the nearest
  // precomputed anchor (prepare_points) within this horizontal-and-vertical distance [m];
  // >= 0. Farther points get their own exact precomputation (cached, see WaveField).
  double anchor_radius = 0.25;

  // Throws std::invalid_argument naming the field, its value and the allowed range.
  void validate() const;
};

// Evaluation strategy (the per-time-step cost does not grow with N^2, N components):
//  - All frequencies are integer multiples of one step df (checked), so every sum and
//    difference frequency is a bin j df, j <= 2 max. At a fixed point the second-order pair
//    sums are precomputed once per point into complex amplitudes per bin (O(N^2), once);
//    after that one time sample costs O(number of bins) (elevation_series, anchors).
//  - First order is always evaluated exactly at the query point (O(N) per call).
//  - Second order at a query point (x, y, z) comes from the nearest anchor (prepare_points)
//    within anchor_radius, else from an exact precomputation at that point, cached (up to
//    kMaxCachedPoints points; beyond that it is computed and discarded, O(N^2) per call).
//    Second-order velocity, acceleration and potential are evaluated at min(z, 0): their
//    stretching above the SWL would be a third-order correction (with kNone they are zero
//    above the SWL). Using the anchor for a displaced point neglects displacement times the
//    gradient of the second-order field (third order for wave-frequency motion).
class WaveField final : public WaveKinematics {
 public:
  static constexpr std::size_t kMaxCachedPoints = 4096;

  // Validates the components (omega > 0, k on the dispersion relation of basin.depth to
  // 1e-8, amplitude >= 0, finite phase, |direction| < 90 deg unless kIdeal), the basin and
  // the options; throws std::invalid_argument naming the component index and field.
  WaveField(std::vector<LinearComponent> components, const Basin& basin,
            const WaveModelOptions& options = {});
  ~WaveField() override;
  WaveField(const WaveField&) = delete;
  WaveField& operator=(const WaveField&) = delete;

  double elevation(double x, double y, double t) const override;
  Eigen::Vector3d velocity(const Eigen::Vector3d& p, double t) const override;
  Eigen::Vector3d acceleration(const Eigen::Vector3d& p, double t) const override;
  double dynamic_pressure(const Eigen::Vector3d& p, double t) const override;
  KinematicsSample sample(const Eigen::Vector3d& p, double t) const override;

  // Tracked points (docs/waves.md, "Tracked points"): with the SIMD kernels and the
  // (direction, frequency) grid of the first-order kernel, the track holds each point's
  // first-order spatial phasors a e^{i (k.x + phase)}, one per component; a call rotates them
  // by e^{i k.(x - x_last)} (a polynomial, no sincos) and applies one time factor
  // e^{-i omega t} per frequency. They are evaluated exactly again every kTrackResync calls of
  // a point and whenever max |k . (x - x_last)| over the components would exceed
  // detail::kTrackMaxAngle (0.1 rad). Everything else is sample()'s. Without the kernels or
  // the grid, track() gives nullptr and sample_tracked is sample().
  static constexpr int kTrackResync = 32;
  std::unique_ptr<PointTrack> track(std::size_t n_points) const override;
  void sample_tracked(std::span<const Eigen::Vector3d> points, double t, PointTrack* track,
                      std::span<KinematicsSample> out) const override;

  // Linear and second-order parts separately (elevation = sum of the two).
  double linear_elevation(double x, double y, double t) const;
  double second_order_elevation(double x, double y, double t) const;

  // The elevation at (x, y) sampled at t_start + i dt, i < n [m]: first order, second order
  // and free waves from one per-point precomputation; O(number of bins) per sample.
  std::vector<double> elevation_series(double x, double y, double t_start, double dt,
                                       std::size_t n) const;

  // The paddle stroke at the still water level of the centre segment (y = width / 2) [m],
  // positive toward +x (the `paddle.stroke` channel): the first-order snake signal; in kFlap2
  // plus the second-order correction that cancels the spurious free waves; all zeros in
  // kIdeal (no paddle).
  std::vector<double> paddle_stroke_series(double t_start, double dt, std::size_t n) const;

  // Precompute the second-order kinematics at fixed anchor points (e.g. the mean positions of
  // the floater's Morison strips and fairleads); replaces earlier anchors. O(N^2) per point.
  void prepare_points(std::span<const Eigen::Vector3d> points);

  const std::vector<LinearComponent>& components() const { return components_; }
  // The spurious free waves in the field (kFlap with second order), or the ones that the
  // kFlap2 correction cancels; empty otherwise.
  const std::vector<LinearComponent>& free_waves() const { return free_waves_; }
  const Basin& basin() const { return basin_; }
  const WaveModelOptions& options() const { return options_; }
  // The frequency step df [Hz] of the bin grid and the highest bin index.
  double frequency_step_hz() const { return df_; }
  int max_bin() const { return max_bin_; }

 private:
  struct PointBins;
  struct PairTable;

  struct Track;
  // sample() with the first-order sums of detail::first_order_sums given (a tracked point) or
  // computed here (first_sums == nullptr), and the second-order anchor given or searched.
  KinematicsSample sample_with(const Eigen::Vector3d& p, double t, const double* first_sums,
                               const std::shared_ptr<const PointBins>* anchor) const;
  // The anchor second_order_bins takes for p (index into anchors_), -1 for none.
  int nearest_anchor(const Eigen::Vector3d& p) const;
  std::shared_ptr<const PointBins> second_order_bins(const Eigen::Vector3d& p) const;
  std::shared_ptr<PointBins> compute_bins(double x, double y, double z, bool kinematics,
                                          bool include_linear) const;
  void time_factors(double t, std::vector<std::complex<double>>* w) const;
  template <bool kKinematics>
  void grid_pair_sums(const std::vector<std::complex<double>>& zc, double z, PointBins* bins) const;

  std::vector<LinearComponent> components_;  // sorted by frequency
  Basin basin_;
  WaveModelOptions options_;
  double df_ = 0.0;
  int max_bin_ = 0;
  std::vector<int> bin_;                   // per component
  std::vector<std::complex<double>> amp_;  // a e^{i phase}
  std::vector<double> kx_, ky_;            // wave vector per component
  // Components of unique frequency f: [freq_first_[f], freq_first_[f + 1]).
  std::vector<std::size_t> freq_first_;
  // Per component, for sample(): amplitude, phase, bin frequency 2 pi df bin [rad/s],
  // g kx / omega, g ky / omega, g k / omega [1/s] and k [rad/m].
  std::vector<double> abs_amp_, phase_, omega_bin_;
  std::vector<double> gkx_over_omega_, gky_over_omega_, gk_over_omega_, k_;
  std::vector<double> unique_omega_, unique_k_;
  std::vector<double> unique_depth_factor_;  // 1 / (1 + e^{-2 k h}) per unique frequency
  std::vector<int> unique_bin_;
  std::unique_ptr<PairTable> pairs_;
  std::vector<LinearComponent> free_waves_;
  std::vector<int> free_bin_;
  std::vector<double> free_kx_, free_ky_, free_g_over_omega_;
  bool free_in_field_ = false;
  // The first-order data on the (direction, frequency) grid for the SIMD kernels of sample()
  // (detail::first_order_sums): per cell d * first_nf_ + f (first_nf_ the frequency count
  // rounded up to four lanes) the component's kx, ky, phase, bin frequency, amplitude a,
  // a kx and a ky, zero for an empty cell. Empty (and the kernels unused) unless every
  // frequency lists its directions in one increasing order and the grid is not much sparser
  // than the components.
  std::vector<double> first_cells_;
  std::size_t first_nd_ = 0, first_nf_ = 0;
  double first_max_[4] = {0.0, 0.0, 0.0, 0.0};  // largest |kx|, |ky|, |phase|, omega
  // The first-order grid above as the SIMD kernels take it.
  detail::FirstOrderCells first_order_cells() const;
  // Per frequency (first_nf_ of them, zero in the padding): k, 1 / (1 + e^{-2kh}), e^{-2kh}
  // and g / omega, for detail::first_order_profiles.
  std::vector<double> first_k_, first_depth_factor_, first_e2kh_, first_g_over_omega_;

  struct Anchor {
    Eigen::Vector3d p;
    std::shared_ptr<const PointBins> bins;
    // (0.49 x the distance to the nearest other anchor)^2: a point nearer than that to this
    // anchor has no other anchor as near (sample_tracked keeps the anchor of a point).
    double alone2 = 0.0;
  };
  std::vector<Anchor> anchors_;
  mutable std::mutex cache_mutex_;
  mutable std::map<std::tuple<double, double, double>, std::shared_ptr<const PointBins>> cache_;
};

}  // namespace basintwin::waves
