// Morison members of a floater, in the body frame (docs/floater.md): cylinders between two
// points and heave plates (discs). Fixed parameters only; the load model is morison.hpp.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

namespace basintwin::hydro {

// A circular cylinder from end_a to end_b (body frame), cut into strips along its axis.
// Transverse loads per strip on its wetted length l_w and volume V_w = (pi D^2 / 4) l_w:
//   fluid inertia (Froude-Krylov + diffraction)  rho V_w (Cp + Ca) a_n,
//   added mass on the body acceleration          rho V_w Ca (in the added-mass matrix),
//   drag                                         1/2 rho Cd D l_w |u_rn| u_rn,
// with a_n, u_rn the components normal to the axis of the fluid acceleration and of the
// relative velocity (fluid minus body). Each capped end below the free surface carries the
// dynamic pressure on its area pi D^2 / 4, an axial added mass Ca_ax rho (2/3) pi (D/2)^3
// (half a sphere of the member's radius: the usual end-effect reference volume) on the fluid
// and on the body acceleration, and an axial drag 1/2 rho Cd_ax (pi D^2 / 4) |u_ra| u_ra.
// Buoyancy is the member's volume below the instantaneous free surface; where the member leaves
// the water, the lid and waterline terms keep the wave pressure from being counted twice
// (docs/floater.md, "Wave pressure"). An uncapped end carries no pressure: the part it joins
// closes the surface there.
struct MemberParams {
  std::string name;                                  // for messages and docs
  Eigen::Vector3d end_a = Eigen::Vector3d::Zero();   // first end, body frame [m]
  Eigen::Vector3d end_b = Eigen::Vector3d::UnitZ();  // second end, body frame [m]
  double diameter = 0.1;                             // D [m], > 0
  double drag = 1.0;                                 // transverse Cd [-], >= 0
  double added_mass = 1.0;                           // transverse Ca [-], >= 0
  double pressure = 1.0;                             // Froude-Krylov scale Cp [-], >= 0
  double axial_drag = 0.0;                           // end Cd_ax [-], >= 0
  double axial_added_mass = 0.0;                     // end Ca_ax [-], >= 0
  // Whether each end is an exposed flat end (a brace ending inside a tank is not): only
  // capped ends carry the end pressure, axial added mass and axial drag.
  bool cap_a = true;
  bool cap_b = true;
  // Target strip length [m], > 0; the member is cut into ceil(L / strip_length) equal strips.
  double strip_length = 0.05;
};

// A heave plate: a disc of diameter D and thickness t centred at `center`, normal `axis`
// (body frame, normalised on use). Axial loads only (its edge area is negligible):
//   fluid inertia  (rho V + A_ax) a_ax,    V = (pi D^2 / 4) t,
//   added mass     A_ax = Ca_ax rho D^3 / 3 on the body acceleration (rho D^3 / 3 is the
//                  potential-flow added mass of a thin disc in unbounded fluid, so Ca_ax = 1
//                  reproduces it),
//   drag           1/2 rho Cd_ax (pi D^2 / 4) |u_ra| u_ra,
// and the buoyancy of V while the centre is below the free surface.
struct HeavePlateParams {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // body frame [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // plate normal, body frame [-]
  double diameter = 0.5;                             // D [m], > 0
  double thickness = 0.01;                           // t [m], >= 0
  double axial_drag = 4.0;                           // Cd_ax [-], >= 0
  double axial_added_mass = 1.0;                     // Ca_ax [-] relative to rho D^3 / 3, >= 0
};

// Empty when valid, else "<what>.<field> = <value> is not allowed: <constraint>".
std::optional<std::string> validation_error(const MemberParams& m, const std::string& what);
std::optional<std::string> validation_error(const HeavePlateParams& p, const std::string& what);

}  // namespace basintwin::hydro
