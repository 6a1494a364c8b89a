#pragma once
// Is a fit physically a freight-wagon link, and do the record's own channels agree with it?
// A unit or mass slip (a record in ms declared s, a mass in tonnes, mm declared m) fits as well
// as the truth, since the element scales with it: only the physics can tell. Two checks:
//  - the fitted link and the record against the declared plausibility ranges
//    (common/plausibility.hpp): stiffnesses, slider limit, damping ratio, stick frequency, rig
//    mass, sampling rate and duration;
//  - a decay's force channel, when it has one, against the fitted link force along the fitted
//    motion: F_meas = a F_link + b by least squares; a = 1 within max(10 %, 5 standard errors)
//    (the hold force k x0 + f0 and the stick stiffness k + k1 are in that one line). A unit slip
//    makes a a power of 1000, and the factor names the slip.
// A fit that fails either is not converged: its `implausible` list says why, and regen refuses
// it unless told --allow-implausible.
#include <vector>

#include "fit/result.hpp"
#include "io/measurement.hpp"

namespace uicfit::fit {

// "" when v is inside the declared range `name` (common/plausibility.hpp), else the value, its
// range and the slip that most likely explains it (a forced test's stiffnesses come from its
// load cell, not from mass and time). inspect and the fit say the same.
std::string implausible(const std::string& name, double v, bool forced = false);

// The slip a force ratio F_meas / F_link of `a` most likely means ("" when a is near 1).
std::string likely_unit_slip(double a);

// Fills R.implausible and R.force_checks; a problem makes R not converged (termination and the
// first warning say why), keeping what the optimiser said in R.optimizer_converged.
void check_plausibility(FitResult& R, const std::vector<Measurement>& tests);

}  // namespace uicfit::fit
