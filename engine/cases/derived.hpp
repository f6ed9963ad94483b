// Quantities derived from a case, computed rather than typed: the columns of the paper's
// test matrix (Aliyar et al. 2024, Table 2) and the limits the validation uses.
#pragma once

#include "engine/cases/case_spec.hpp"

namespace basintwin::cases {

// The basin a case runs in when it names none: the paper's DHI deep water basin.
inline constexpr const char* kDefaultBasinId = "dhi-deep-water-basin";

struct DerivedQuantities {
  double eta_peak = 0.0;          // focus amplitude A, or H/2 for a regular wave [m]
  double period = 0.0;            // Tp (focused) or T (regular) [s]
  double kp_deep = 0.0;           // (2 pi / Tp)^2 / g, as the paper's table uses [rad/m]
  double kp_finite = 0.0;         // from omega^2 = g k tanh(k h) [rad/m]
  double kp_eta_peak = 0.0;       // kp_deep * eta_peak [-]
  double kp_h = 0.0;              // kp_deep * h [-]
  double lp_deep = 0.0;           // 2 pi / kp_deep [m]
  double lp_finite = 0.0;         // 2 pi / kp_finite [m]
  double steepness = 0.0;         // Hs / Lp with the deep-water Lp, as the paper's text [-]
  double steepness_finite = 0.0;  // Hs / Lp with the finite-depth Lp [-]
};

// Zero for still water.
DerivedQuantities derive(const CaseSpec& spec);

// The schema's defaults of a focused group (docs/cases.md): the band [0.5, 2.5] / Tp [Hz]
// and 15 directions when spread (1 when long-crested).
double default_f_min_hz(double tp);
double default_f_max_hz(double tp);
int default_direction_count(double spreading_deg);

// Most components a focused group may have (wave.n_frequencies).
inline constexpr int kMaxFrequencies = 4096;

// Fewest components across [f_min, f_max] whose spacing df gives a repeat period 1/df of at
// least the run's duration, so that the focused group happens once per run.
int minimum_frequency_count(double f_min_hz, double f_max_hz, double duration);

// The default component count: a repeat period of twice the duration (the group, focused
// mid-run, does not recur within the run, nor does its spurious free packet), but at most
// kMaxFrequencies as long as that still gives a repeat period of the duration (long runs:
// F14 past 2298 s); never below minimum_frequency_count.
int default_frequency_count(double f_min_hz, double f_max_hz, double duration);

// Largest focus amplitude below breaking by Miche's criterion on the focused crest-to-
// trough height 2A <= 0.142 Lp tanh(kp h) (finite-depth Lp) [m].
double breaking_focus_amplitude(double tp, double depth);

// Miche's limit on a regular wave's height H <= 0.142 L tanh(k h) [m].
double breaking_height(double period, double depth);

}  // namespace basintwin::cases
