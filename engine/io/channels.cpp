#include "engine/io/channels.hpp"

#include <array>
#include <initializer_list>
#include <span>

namespace basintwin::io {

namespace {

// Removes the first suffix of the list that `name` ends with (whole suffixes after a dot).
std::string_view strip_one(std::string_view name, std::span<const std::string_view> suffixes) {
  for (const std::string_view suffix : suffixes) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) {
      return name.substr(0, name.size() - suffix.size());
    }
  }
  return name;
}

constexpr std::array<std::string_view, 8> kPartSuffixes{".odd", ".even", ".even_sub", ".even_super",
                                                        ".h0",  ".h1",   ".h2",       ".h3"};
constexpr std::array<std::string_view, 4> kLoadPartSuffixes{".hydrostatic", ".inertia",
                                                            ".added_mass", ".drag"};

bool is_one_of(std::string_view name, std::initializer_list<std::string_view> names) {
  for (const std::string_view n : names) {
    if (name == n) return true;
  }
  return false;
}

}  // namespace

std::string_view channel_base(std::string_view name) {
  return strip_one(strip_one(name, kPartSuffixes), kLoadPartSuffixes);
}

std::string_view channel_unit(std::string_view name) {
  const std::string_view base = channel_base(name);
  if (base.starts_with("eta.") || is_one_of(base, {"paddle.stroke", "surge", "sway", "heave"})) {
    return "m";
  }
  if (is_one_of(base, {"roll", "pitch", "yaw"})) return "deg";
  if (base.starts_with("tension.") || is_one_of(base, {"force.Fx", "force.Fy", "force.Fz",
                                                       "mooring.Fx", "mooring.Fy", "mooring.Fz"})) {
    return "N";
  }
  if (is_one_of(base,
                {"force.Mx", "force.My", "force.Mz", "mooring.Mx", "mooring.My", "mooring.Mz"})) {
    return "N m";
  }
  return "";
}

}  // namespace basintwin::io
