// A case as the OpenFOAM tank's input: the basin's flume, the case's resolution and gauges,
// and the paddle signal of the engine's own wavemaker (the `paddle.stroke` channel an engine
// run records), so that both solvers are driven alike (docs/cfd.md).
#pragma once

#include "engine/cases/case_spec.hpp"
#include "engine/cfd/tank.hpp"

namespace basintwin::cfd {

// The tank of a case whose solver is "openfoam" (validated by the case rules). The stroke
// is the engine's paddle signal sampled at the case's output rate over [0, duration], its
// first peak period tapered in so that the flap starts from rest (taper_start, tank.hpp). Throws
// std::invalid_argument naming the field for a case the tank cannot run (a gauge outside the
// working section).
TankInput tank_input(const cases::CaseSpec& spec);

// The stroke's sampling: t = i / output_rate_hz, i < tank_samples(spec).
std::size_t tank_samples(const cases::CaseSpec& spec);

// The version of what makes a tank run's results: the engine's (its paddle signal drives the
// flap) and the tank generator's revision, "basintwin-engine 0.1.0 physics 3; tank 3".
std::string tank_engine_version();

}  // namespace basintwin::cfd
