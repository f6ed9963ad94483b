// The phase sets a group of phase twins may have, and how messages write a phase list.
#pragma once

#include <string>
#include <vector>

namespace basintwin::server {

// The two phase sets a group may have [deg].
inline const std::vector<double> kPairPhases{0.0, 180.0};
inline const std::vector<double> kFourPhases{0.0, 90.0, 180.0, 270.0};

// "[0, 180]".
std::string phase_list_text(const std::vector<double>& phases);

}  // namespace basintwin::server
