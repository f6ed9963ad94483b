// The Morison load model of a floater: strip loads of its members and heave plates, the
// incident pressure integrated over the instantaneous wetted surface of the displaced members
// (nonlinear hydrostatics and Froude-Krylov, each half of the pressure counted once), and the
// constant added-mass matrix assembled from the members. See
// members.hpp for the per-strip formulas and docs/floater.md for the choices.
//
// Data kinds: MorisonParams (fixed), FluidSamples (inputs: the wave kinematics at the strips,
// refreshed by sample()), HydroLoads (outputs). The model has no state of its own.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "engine/body/pose.hpp"
#include "engine/hydro/members.hpp"
#include "engine/waves/kinematics.hpp"

namespace basintwin::hydro {

struct MorisonParams {
  std::vector<MemberParams> members;
  std::vector<HeavePlateParams> plates;
  double water_density = 1000.0;  // rho [kg/m^3] (fresh water in the basin)
  double gravity = 9.81;          // g [m/s^2]
};

// Fluid kinematics at every sample point of the model (strips, capped ends, plates, in that
// order), as returned by the wave model.
struct FluidSamples {
  double time = 0.0;
  std::vector<waves::KinematicsSample> points;
};

// Loads about the body frame's origin (basin frame), split by physics for tests and outputs.
// The incident pressure p = -rho g z + p_d is split by its two halves (docs/floater.md, "Wave
// pressure"): the still-water part is `hydrostatic`, the wave's dynamic pressure p_d (with
// p_d = rho g eta on the free surface) and the diffraction inertia are `fluid_inertia`.
struct HydroLoads {
  // -rho g z on the instantaneous wetted surface: the buoyancy of the volume below the free
  // surface less that pressure on the lid where a member leaves the water (rho g A d for a
  // vertical column with its bottom at depth d, whatever the wave).
  body::Wrench hydrostatic;
  // p_d on the wetted surface (Froude-Krylov, scaled by Cp) and diffraction inertia (Ca) on
  // the fluid acceleration.
  body::Wrench fluid_inertia;
  body::Wrench drag;  // quadratic drag on the relative velocity
  body::Wrench total() const {
    body::Wrench w = hydrostatic;
    w += fluid_inertia;
    w += drag;
    return w;
  }
};

// What loads() evaluates: drag and fluid inertia can be switched off (tests, statics).
struct LoadSelection {
  bool hydrostatic = true;
  bool fluid_inertia = true;
  bool drag = true;
};

class MorisonModel {
 public:
  // Throws std::invalid_argument naming the member/plate and field when invalid.
  explicit MorisonModel(MorisonParams params);

  const MorisonParams& params() const { return params_; }
  std::size_t strip_count() const { return strips_.size(); }
  std::size_t sample_count() const { return strips_.size() + caps_.size() + plates_.size(); }

  // Basin-frame points where the kinematics are needed for a body at `pose`: the strip
  // centres (moved below the free surface of `previous` for a strip that crosses it), the
  // capped ends and the plate centres. Use the mean pose's points as the wave field's
  // anchors (WaveField::prepare_points).
  std::vector<Eigen::Vector3d> sample_points(const body::Pose& pose,
                                             const FluidSamples* previous = nullptr) const;

  // Samples the wave kinematics at sample_points(pose, samples) at time t into `samples`
  // (in place; the previous contents give the free surface used to place crossing strips).
  // waves == nullptr is still water. With a `track` from waves->track(sample_count()) the
  // points are sampled as tracked points (WaveKinematics::sample_tracked): the caller samples
  // the same body from call to call (a KinematicsHistory's nodes).
  void sample(const waves::WaveKinematics* waves, const body::Pose& pose, double t,
              FluidSamples& samples, waves::PointTrack* track = nullptr) const;

  // Still-water samples (every quantity zero) of the right size.
  FluidSamples still_water() const;

  // Loads for a body at (pose, twist) in the sampled fluid, about pose.position.
  HydroLoads loads(const body::Pose& pose, const body::Twist& twist, const FluidSamples& fluid,
                   const LoadSelection& which = {}) const;

  // Constant added-mass matrix, body axes, about the body-frame point `about` [kg, kg m,
  // kg m^2], from the strips, ends and plates that are submerged for a body at `pose` in
  // still water (the static equilibrium; kept constant in the body frame).
  body::Matrix6d added_mass_matrix(const body::Pose& pose, const Eigen::Vector3d& about) const;

  // Displaced volume [m^3] and its centroid (basin frame) at `pose` in still water.
  double displaced_volume(const body::Pose& pose, Eigen::Vector3d* centroid = nullptr) const;

 private:
  struct Strip {
    Eigen::Vector3d a, b;  // strip end points, body frame
    Eigen::Vector3d mid;   // (a + b) / 2, body frame
    Eigen::Vector3d axis;  // unit axis a -> b, body frame
    double length = 0.0;   // [m]
    double area = 0.0;     // pi D^2 / 4 [m^2]
    double diameter = 0.0;
    double cd = 0.0, ca = 0.0, cp = 0.0;
  };
  // A member's strips are strips_[first, first + count): one straight cylinder.
  struct Member {
    std::size_t first = 0, count = 0;
    Eigen::Vector3d a, axis;     // end a and unit axis a -> b, body frame
    double length = 0.0;         // [m]
    double area = 0.0;           // pi D^2 / 4 [m^2]
    double second_moment = 0.0;  // pi D^4 / 64 [m^4]
    double diameter = 0.0;       // D [m]
    double cp = 0.0;
    // Per strip (all strips of a member are alike): half the strip's vector a -> b (body
    // frame), its volume pi D^2 / 4 l [m^3], Cp + Ca, and the drag factor 1/2 rho Cd D l.
    Eigen::Vector3d strip_half = Eigen::Vector3d::Zero();
    double strip_volume = 0.0;
    double inertia_coefficient = 0.0;
    double drag_factor = 0.0;
  };
  // The lid, waterline and oblique-cut terms of a member that the free surface cuts, with
  // `wet` [m] of its axis below the surface (docs/floater.md, "Wave pressure"), added to `out`.
  // `rot` is pose.rotation().
  void add_waterline_terms(const Member& m, const body::Pose& pose, const Eigen::Matrix3d& rot,
                           double wet, const LoadSelection& which, HydroLoads& out) const;
  struct Cap {
    Eigen::Vector3d center;               // body frame
    Eigen::Vector3d normal;               // outward, body frame
    double area = 0.0, end_volume = 0.0;  // pi D^2 / 4, (2/3) pi r^3
    double cd = 0.0, ca = 0.0, cp = 0.0;
  };
  struct Plate {
    Eigen::Vector3d center, normal;
    double area = 0.0, volume = 0.0, added_mass = 0.0;  // [m^2], [m^3], [kg]
    double cd = 0.0;
  };
  // Wet fraction of a strip with basin-frame ends za, zb below eta, and the wet centroid.
  static double wet_fraction(double za, double zb, double eta);

  MorisonParams params_;
  std::vector<Member> members_;
  std::vector<Strip> strips_;
  std::vector<Cap> caps_;
  std::vector<Plate> plates_;
};

}  // namespace basintwin::hydro
