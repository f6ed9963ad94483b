// What the channel names of docs/conventions.md measure: their base channel and their unit.
// One place for the engine, the server and the offline tools (the CLI, the dashboard and the
// Python client keep their own copy of the unit table in their languages).
#pragma once

#include <string_view>

namespace basintwin::io {

// The channel a (possibly derived) name belongs to: a decomposed part's suffix (".odd",
// ".even", ".even_sub", ".even_super", ".h0" .. ".h3") and then a load part's suffix
// (".hydrostatic", ".inertia", ".added_mass", ".drag") are removed:
// "force.Fx.drag.even_sub" -> "force.Fx". Other names are returned as they are.
std::string_view channel_base(std::string_view name);

// The unit of a channel named as in docs/conventions.md, or of any part of one: "m" (eta.*,
// paddle.stroke, surge, sway, heave), "deg" (roll, pitch, yaw), "N" (tension.*, force.F*,
// mooring.F*), "N m" (force.M*, mooring.M*); "" when the name is none of these.
std::string_view channel_unit(std::string_view name);

}  // namespace basintwin::io
