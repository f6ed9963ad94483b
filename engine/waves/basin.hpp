// The wave basin: depth, flap hinge height and plan dimensions (docs/conventions.md frame:
// x from the mean wavemaker position toward the beach, y along the wavemaker from one side
// wall, z up from the still water level).
#pragma once

namespace basintwin::waves {

struct Basin {
  // Still water depth h [m]. The paper's basin (DHI deep water basin): 3 m.
  double depth = 3.0;
  // Height l of the flap hinge above the bed [m]; the flap draft is d = h - l. 0 is a flap
  // hinged at the bed (Biesel's classic flap). The paper's basin: 1.5 m.
  double hinge_height = 1.5;
  // Width along the wavemaker (y) [m]; the centre paddle segment is at y = width / 2.
  double width = 30.0;
  // Length from the wavemaker to the end of the beach (x) [m].
  double length = 20.0;

  // Throws std::invalid_argument naming the field, its value and the allowed range:
  // depth > 0, 0 <= hinge_height < depth, width > 0, length > 0 (all finite).
  void validate() const;
};

}  // namespace basintwin::waves
