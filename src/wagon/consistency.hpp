#pragma once
// A parameter set held to its own laws (issue 49). The checks, at the set's static equilibrium:
//
//   links     k ~ N / l  and  T0 ~ mu N                 (the pendulum and Coulomb laws the set
//             declares in each direction, N the static vertical load of a box), within
//             link_law_tolerance (T0 the first branch's, as the load-dependent wagon scales it: the
//             further branches in proportion); a link with load_dependent = "yes" follows them by construction
//   damping   zeta_z = c_z / (2 sqrt(k_t m_b))          (k_t the vertical spring's tangent stiffness
//             at the static deflection, m_b = N / g the sprung mass over a box)
//             zeta_l = c / (2 sqrt((k + k1) m_b))        (a link's viscous part in stick)
//   masses    I_a + I_b >= I_c for the three principal moments (true of every rigid body), the
//             radii of gyration sqrt(I / m) inside the body's extent, the centre of mass inside
//             the body, every box and wheel loaded, the axle load and the payload against the
//             analogue wagon's limits, the tare beside the analogue's
//
// Each finding is a row: what was checked, the set's value, what the law or range gives, and a
// verdict. A warning means the set contradicts itself (or a stated range); a note is information.
#include <string>
#include <utility>
#include <vector>

#include "common/param_spec.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::wagon {

// The checks' tolerances and ranges, declared once (help, docs/parameters.md, the messages).
inline constexpr ParamSpec kConsistencySpecs[] = {
    {"link_law_tolerance", "-",
     "largest relative difference of a link's k from N / pendulum_length and of its (first branch's) slider limit T0 from mu N at the static box load "
     "(the same 5 % as regen's load-state rule)",
     0.05, 0.0, 1.0},
    {"vertical_damping_ratio", "-",
     "viscous vertical damping ratio c_z / (2 sqrt(k_t m_b)) at each box, an assumed range: the parabolic spring's small friction carried "
     "as viscous damping; below 1 % the body's bounce and pitch are all but undamped, above 40 % the spring is nearly locked",
     0.03, 0.01, 0.40},
    {"link_damping_ratio", "-", "viscous damping ratio c / (2 sqrt((k + k1) m_b)) of a link in stick (the fit's plausibility range)", 0.01, 0.0,
     0.5},
    {"axle_load", "kg", "static axle load, wheelset included (Hbbins-tt 309, the 10 m wheelbase analogue: 22.5 t)", 18000.0, 0.0, 22500.0},
    {"payload", "kg", "freight mass (Hbbins-tt 309: load limit 28.5 t)", 20000.0, 0.0, 28500.0},
    {"tare", "kg", "car body and both wheelsets (Hbbins-tt 309: tare 16.3 t), a difference above 15 % is a warning", 16300.0, 16300.0 * 0.85,
     16300.0 * 1.15},
};

struct Finding {
  std::string check;     // "suspension.longitudinal.k against N / pendulum_length"
  std::string value;     // the set's value, with its unit
  std::string expected;  // what the law or range gives
  bool warning = false;  // the set contradicts itself or a stated range
  std::string detail;    // why, in a sentence (empty for a plain pass)
};

struct ConsistencyReport {
  std::vector<Finding> findings;
  double box_load_N = 0;          // N, mean static vertical load of a box
  double total_mass_kg = 0;       // kg, body, freight and both wheelsets
  size_t warnings() const;
};

ConsistencyReport check_consistency(const Parameters& P);

// N, the static box load a file's masses give: a quarter of body and freight, times g.
double static_box_load(const io::ParamFile& f, const io::ParamSchema& schema);

// A link at another load than its values were set for: k = N / l and T0 = mu N are linear in N,
// so k and T0 scale with the load ratio; k1, c, the further branches and the static peak are
// scaled in proportion (an assumption the callers state). Returns (key, old value) of each value
// it changed; keys the file does not set stay at their defaults.
std::vector<std::pair<std::string, double>> scale_link_with_load(io::ParamFile& f, const std::string& slot, double ratio);

// "suspension.longitudinal.k = 400 kN/m is 59 % below N / pendulum_length = 968 kN/m ...", one line
// per warning, for the commands that read a set and say so on stderr.
std::vector<std::string> warning_lines(const ConsistencyReport& R);

}  // namespace uicfit::wagon
