#pragma once
// What a rig test on one UIC link position of a freight wagon can physically be, declared once:
// the sidecar writer's unit guesses, `inspect`'s warnings, the fit's plausibility verdict and
// regen's refusal all read these ranges. They are wide on purpose (a link of any two-axle
// freight wagon, empty to fully loaded, lateral or longitudinal): a value outside is not a
// surprising link, it is a unit or mass slip — a record in ms read as s is 1000 times slower,
// a mass in tonnes 1000 times lighter.
#include <span>
#include <string>
#include <string_view>

#include "common/param_spec.hpp"

namespace uicfit::plausible {

inline constexpr ParamSpec kRanges[] = {
    {"rig.mass", "kg", "moving mass of a rig test on one link position (a quarter of an empty to loaded wagon)", 3391.0, 300.0, 30000.0},
    {"sample_rate", "Hz", "sampling rate of a rig recording", 200.0, 10.0, 1e5},
    {"duration", "s", "length of a rig recording", 20.0, 0.1, 3600.0},
    {"displacement_span", "m", "largest minus smallest displacement of a rig test", 0.05, 2e-4, 0.3},
    {"force_span", "N", "largest minus smallest force of a rig test", 2e4, 50.0, 2e6},
    {"apparent_stiffness", "N/m", "force span over displacement span of a rig test", 1e6, 1e4, 1e8},
    {"k", "N/m", "main (pendulum) spring of a UIC link", 2.4e5, 1e4, 1e7},
    {"k1", "N/m", "series spring of the dry-friction branch", 1.9e6, 1e4, 1e8},
    {"T0", "N", "slider limit of the dry-friction branch", 2000.0, 50.0, 1e5},
    {"damping_ratio", "-", "viscous damping ratio c / (2 sqrt((k + k1) m)) in stick", 0.01, 0.0, 0.5},
    {"stick_frequency", "Hz", "natural frequency sqrt((k + k1) / m) / (2 pi) of the stuck link", 3.6, 0.3, 30.0},
    {"c", "N s/m", "viscous damping as a force per velocity (forced tests: their model has no mass)", 1000.0, 0.0, 1e6},
};
// Which rows judge which test (the fit's plausibility, issue 45): a decay's model carries the rig
// mass (its stick frequency and damping ratio are the mass's); a forced test's model,
// F = k x + f + c xdot, has none, so it is judged by k, k1, T0 and c as a force per velocity.
bool applies_to_forced(std::string_view name);
bool applies_to_decay(std::string_view name);

// The declaration named `name` (a logic error when there is none).
const ParamSpec& range(std::string_view name);

// "" when v is inside the range, else "'name' = v unit is outside lo to hi unit (doc)".
std::string outside(std::string_view name, double v);

// The range as "lo to hi unit" for messages.
std::string span_text(const ParamSpec& s);

}  // namespace uicfit::plausible
