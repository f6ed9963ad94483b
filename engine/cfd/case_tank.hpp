// A case as the OpenFOAM tank's input: the basin's flume, the case's resolution and gauges,
// and the paddle signal of the engine's own wavemaker (the `paddle.stroke` channel an engine
// run records), so that both solvers are driven alike (docs/cfd.md).
#pragma once

#include <cstddef>
#include <vector>

#include "engine/cases/case_spec.hpp"
#include "engine/cfd/tank.hpp"
#include "engine/waves/wave_field.hpp"

namespace basintwin::cfd {

// The tank of a case whose solver is "openfoam" (validated by the case rules). The stroke
// is the engine's paddle signal sampled at the case's output rate over [0, duration], its
// first peak period tapered in so that the flap starts from rest (taper_start, tank.hpp). Throws
// std::invalid_argument naming the field for a case the tank cannot run (a gauge outside the
// working section).
TankInput tank_input(const cases::CaseSpec& spec);

// The snake wavemaker's stroke at the still water level at y along the wavemaker [m],
// sampled at t0 + i dt for i < n: the engine's first-order snake signal (each component's
// stroke phased by k sin(direction) y, reduced by cos(direction); docs/waves.md) and, in
// flap2, the correction of its spurious free waves, the same sum that
// WaveField::paddle_stroke_series takes at the centre segment (y = width / 2). All zeros for
// `ideal` generation.
std::vector<double> snake_stroke_series(const waves::WaveField& field, double y, double t0,
                                        double dt, std::size_t n);

// The stroke's sampling: t = i / output_rate_hz, i < tank_samples(spec).
std::size_t tank_samples(const cases::CaseSpec& spec);

// The version of what makes a tank run's results: the engine's (its paddle signal drives the
// flap) and the tank generator's revision, "basintwin-engine 0.1.0 physics 3; tank 4".
std::string tank_engine_version();

}  // namespace basintwin::cfd
