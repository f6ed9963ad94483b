// Internal to engine/sim: wave kinematics at a floater's Morison sample points on a coarse
// time grid, interpolated in time (shared by the coupled run and the driven runs).
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <functional>
#include <memory>
#include <vector>

#include "engine/body/pose.hpp"
#include "engine/hydro/morison.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/waves/kinematics.hpp"

namespace basintwin::sim::detail {

// Wave kinematics at the strips on a coarse time grid t_j = j * interval, sampled at the
// strips of the pose predicted for t_j, and interpolated in time by the cubic Lagrange
// polynomial through t_{j-1} .. t_{j+2} (interpolation error ~ (omega interval)^4 / 40: 1e-5
// at the second harmonic of a 2 s wave for a 25 ms interval). This is what makes the cost of
// the wave model independent of the body's step. The strips are the wave model's tracked
// points (WaveKinematics::sample_tracked): they move little from one node to the next.
class KinematicsHistory {
 public:
  using Predictor = std::function<body::Pose(double t)>;
  KinematicsHistory(const hydro::MorisonModel& model, const waves::WaveKinematics* waves,
                    double interval, RunTimings& timings)
      : model_(model),
        waves_(waves),
        interval_(interval),
        timings_(timings),
        track_(waves != nullptr ? waves->track(model.sample_count()) : nullptr) {}

  // Fills the four nodes around t0 (the start of the run) for a body held at `pose`.
  void start(double t0, const body::Pose& pose) {
    base_ = t0;
    cached_ = false;
    for (int i = 0; i < 4; ++i) {
      nodes_[i] = model_.still_water();
      take(nodes_[i], base_ + (i - 1) * interval_, pose);
      take(nodes_[i], base_ + (i - 1) * interval_, pose);  // second pass: crossing strips at eta
    }
  }

  // The same for a body whose pose at each node time is known (a prescribed motion).
  void start(double t0, const Predictor& pose_at) {
    base_ = t0;
    cached_ = false;
    for (int i = 0; i < 4; ++i) {
      const double t = base_ + (i - 1) * interval_;
      const body::Pose pose = pose_at(t);
      nodes_[i] = model_.still_water();
      take(nodes_[i], t, pose);
      take(nodes_[i], t, pose);  // second pass: crossing strips at eta
    }
  }

  // The kinematics at time t, advancing the grid as needed with the predictor.
  const hydro::FluidSamples& at(double t, const Predictor& predict) {
    if (waves_ == nullptr) {
      if (result_.points.empty()) result_ = model_.still_water();
      return result_;
    }
    while (t > base_ + interval_ * (1.0 + 1e-9)) {
      cached_ = false;
      std::rotate(nodes_.begin(), nodes_.begin() + 1, nodes_.end());
      base_ += interval_;
      nodes_[3] = nodes_[2];
      const double t_new = base_ + 2.0 * interval_;
      take(nodes_[3], t_new, predict(t_new));
    }
    // The same time on the same nodes (the two middle stages of an RK4 step, the output
    // sample after the last stage): the same interpolation.
    if (cached_ && t == result_.time) return result_;
    const double u = (t - base_) / interval_;
    const double w[4] = {-u * (u - 1.0) * (u - 2.0) / 6.0, (u + 1.0) * (u - 1.0) * (u - 2.0) / 2.0,
                         -(u + 1.0) * u * (u - 2.0) / 2.0, (u + 1.0) * u * (u - 1.0) / 6.0};
    result_.time = t;
    result_.points.resize(nodes_[0].points.size());
    // The sums in the order of a loop from zero over the nodes (0 + w0 n0 = w0 n0 exactly),
    // written out so that the compiler keeps them in registers.
    auto cubic = [&w](double a, double b, double c, double d) {
      return ((w[0] * a + w[1] * b) + w[2] * c) + w[3] * d;
    };
    const std::vector<waves::KinematicsSample>& n0 = nodes_[0].points;
    const std::vector<waves::KinematicsSample>& n1 = nodes_[1].points;
    const std::vector<waves::KinematicsSample>& n2 = nodes_[2].points;
    const std::vector<waves::KinematicsSample>& n3 = nodes_[3].points;
    for (std::size_t i = 0; i < result_.points.size(); ++i) {
      waves::KinematicsSample& r = result_.points[i];
      const waves::KinematicsSample &a = n0[i], &b = n1[i], &c = n2[i], &d = n3[i];
      r.elevation = cubic(a.elevation, b.elevation, c.elevation, d.elevation);
      for (int k = 0; k < 3; ++k) {
        r.velocity[k] = cubic(a.velocity[k], b.velocity[k], c.velocity[k], d.velocity[k]);
        r.acceleration[k] =
            cubic(a.acceleration[k], b.acceleration[k], c.acceleration[k], d.acceleration[k]);
      }
      r.dynamic_pressure =
          cubic(a.dynamic_pressure, b.dynamic_pressure, c.dynamic_pressure, d.dynamic_pressure);
      r.wet = a.wet || b.wet || c.wet || d.wet;
    }
    cached_ = true;
    return result_;
  }

 private:
  void take(hydro::FluidSamples& s, double t, const body::Pose& pose) {
    const auto t0 = std::chrono::steady_clock::now();
    model_.sample(waves_, pose, t, s, track_.get());
    timings_.waves += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  const hydro::MorisonModel& model_;
  const waves::WaveKinematics* waves_;
  double interval_;
  RunTimings& timings_;
  // The strips as tracked points of the wave model (their first-order phasors carried from
  // node to node: WaveKinematics::sample_tracked), or nullptr.
  std::unique_ptr<waves::PointTrack> track_;
  double base_ = 0.0;  // t_j: time of nodes_[1]
  std::array<hydro::FluidSamples, 4> nodes_;
  hydro::FluidSamples result_;
  bool cached_ = false;  // result_ is the interpolation at result_.time on the current nodes
};

}  // namespace basintwin::sim::detail
