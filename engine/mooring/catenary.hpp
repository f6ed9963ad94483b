// The analytic elastic catenary of a single line in a vertical plane (Irvine 1981, "Cable
// Structures"; the form used by MAP++ and MoorDyn's Catenary routine): a uniform line of
// weight w [N/m] and axial stiffness EA [N], with an optional frictionless horizontal
// seabed at the anchor's level on which part of the line may rest.
//
// With the anchor at the origin, the fairlead at horizontal span l and height h above it,
// horizontal tension H and vertical fairlead tension V:
//  - freely hanging (V >= w L, or no seabed):
//      l = H/w [asinh(V/H) - asinh((V - wL)/H)] + H L / EA
//      h = H/w [sqrt(1 + (V/H)^2) - sqrt(1 + ((V - wL)/H)^2)] + (V L - w L^2 / 2) / EA
//  - resting on the seabed over the unstretched length L_B = L - V/w (V < w L):
//      l = L_B + H/w asinh(V/H) + H L / EA
//      h = H/w [sqrt(1 + (V/H)^2) - 1] + V^2 / (2 EA w)
#pragma once

#include <Eigen/Core>
#include <string>

namespace basintwin::mooring {

struct CatenaryProblem {
  double horizontal_span = 0.0;    // l [m], > 0 (a vertical line is straight: no catenary)
  double vertical_span = 0.0;      // h [m], fairlead height above the anchor
  double length = 0.0;             // unstretched length L [m], > 0
  double weight_per_length = 0.0;  // weight in water w [N/m], > 0
  double axial_stiffness = 0.0;    // EA [N], > 0
  // True: the anchor lies on a horizontal frictionless seabed and the line may rest on it.
  bool seabed = false;
};

struct CatenarySolution {
  bool converged = false;
  std::string message;  // why not, when not converged
  int iterations = 0;
  double horizontal_tension = 0.0;  // H [N], the same all along the line
  double fairlead_vertical = 0.0;   // V_F [N], vertical tension at the fairlead
  double anchor_vertical = 0.0;     // V_A = max(V_F - w L, 0) on a seabed, V_F - w L without [N]
  double grounded_length = 0.0;     // L_B [m], unstretched length resting on the seabed
  double fairlead_tension() const;  // sqrt(H^2 + V_F^2) [N]
};

// Solves for H and V_F by Newton's method (the MAP++ starting guess). Throws
// std::invalid_argument for an invalid problem (the message names the field); a problem
// without a solution (e.g. a line too short to reach even when stretched is fine, but a
// non-finite result) comes back with converged = false and a message.
CatenarySolution solve_catenary(const CatenaryProblem& problem);

// Point of the line at unstretched arc length s [m] from the anchor (0 <= s <= L):
// (horizontal distance from the anchor, height above the anchor) [m].
Eigen::Vector2d catenary_point(const CatenaryProblem& problem, const CatenarySolution& solution,
                               double s);

// Axial tension at unstretched arc length s [m] from the anchor [N].
double catenary_tension(const CatenaryProblem& problem, const CatenarySolution& solution, double s);

}  // namespace basintwin::mooring
