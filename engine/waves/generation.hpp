// How the waves are made and how their kinematics are taken above the still water level
// (docs/waves.md), with the one table of the names that case files use (docs/cases.md):
// "ideal", "flap", "flap2"; "wheeler", "vertical", "extrapolation", "none".
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace basintwin::waves {

enum class Generation {
  kIdeal,  // the target field itself, no paddle (paddle.stroke is all zeros)
  kFlap,   // first-order flap signal: bound waves plus spurious free waves (the paper's basin)
  kFlap2,  // flap with the second-order correction: bound waves, no spurious free waves
};

// Kinematics above the still water level (z > 0) and, for Wheeler, everywhere.
enum class Stretching {
  kWheeler,              // evaluate at z' = h (z - eta) / (h + eta) (Wheeler 1970)
  kVertical,             // constant above the SWL: the value at z = 0
  kLinearExtrapolation,  // value at z = 0 plus z times the vertical gradient at z = 0
  kNone,                 // cut at the SWL: zero above z = 0
};

inline constexpr std::array<std::pair<std::string_view, Generation>, 3> kGenerationNames{
    {{"ideal", Generation::kIdeal}, {"flap", Generation::kFlap}, {"flap2", Generation::kFlap2}}};
// "extrapolation" is what case files have always written (and what the canonical spec, hence
// the server's reuse key, holds).
inline constexpr std::array<std::pair<std::string_view, Stretching>, 4> kStretchingNames{
    {{"wheeler", Stretching::kWheeler},
     {"vertical", Stretching::kVertical},
     {"extrapolation", Stretching::kLinearExtrapolation},
     {"none", Stretching::kNone}}};

namespace detail {
template <typename Table, typename Enum>
std::string_view name_in(const Table& table, Enum value) {
  for (const auto& [n, e] : table) {
    if (e == value) return n;
  }
  return "?";
}
template <typename Table>
auto value_in(const Table& table, std::string_view name, const char* what) {
  for (const auto& [n, e] : table) {
    if (n == name) return e;
  }
  std::string names;
  for (const auto& [n, e] : table) names += (names.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument(std::string(what) + " = \"" + std::string(name) +
                              "\" is not allowed: it must be one of " + names);
}
}  // namespace detail

inline std::string_view to_string(Generation generation) {
  return detail::name_in(kGenerationNames, generation);
}
inline std::string_view to_string(Stretching stretching) {
  return detail::name_in(kStretchingNames, stretching);
}
// Throw std::invalid_argument naming the value and the allowed names.
inline Generation parse_generation(std::string_view name) {
  return detail::value_in(kGenerationNames, name, "generation");
}
inline Stretching parse_stretching(std::string_view name) {
  return detail::value_in(kStretchingNames, name, "stretching");
}

}  // namespace basintwin::waves
