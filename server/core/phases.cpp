#include "server/core/phases.hpp"

#include "server/core/errors.hpp"

namespace basintwin::server {

std::string phase_list_text(const std::vector<double>& phases) {
  std::string text = "[";
  for (std::size_t i = 0; i < phases.size(); ++i) {
    text += (i ? ", " : "") + format_number(phases[i]);
  }
  return text + "]";
}

}  // namespace basintwin::server
