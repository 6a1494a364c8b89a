#pragma once
// Parameters: the simulator's parameter set (one TOML file per vehicle state under params/), as
// in the seed's Parameters class. Every value is declared once below (name, unit, doc, default,
// bounds); the declaration drives parsing, validation, help and the written files.
#include <array>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include "common/constants.hpp"
#include "friction/uic_link.hpp"
#include "io/param_file.hpp"

namespace uicfit::wagon {

inline constexpr ParamSpec kCarBodySpecs[] = {
    {"mass", "kg", "car body mass without freight", 13563.0, 0.0, 1e6, true},
    {"com_x", "m", "centre of mass from the front end", 8.005, 0.0, 100.0},
    {"com_y", "m", "centre of mass from the left side", 1.45, 0.0, 10.0},
    {"com_z", "m", "centre of mass above the underframe", 0.802, -5.0, 10.0},
    {"I_roll", "kg m^2", "roll inertia about the centre of mass", 32675.0, 0.0, 1e9, true},
    {"I_pitch", "kg m^2", "pitch inertia about the centre of mass", 413097.0, 0.0, 1e9, true},
    {"I_yaw", "kg m^2", "yaw inertia about the centre of mass", 413097.0, 0.0, 1e9, true},
};
inline constexpr ParamSpec kGeometrySpecs[] = {
    {"wheelbase", "m", "distance between the wheelsets", 10.0, 0.0, 50.0, true},
    {"box_half_track", "m", "lateral distance of an axle-box suspension from the centre line", 1.0, 0.0, 5.0, true},
    {"attachment_z", "m", "height of the suspension attachment above the underframe", 0.0, -3.0, 3.0},
    {"wheel_diameter", "m", "wheel running-circle diameter", 0.92, 0.0, 2.0, true},
};
inline constexpr ParamSpec kFreightSpecs[] = {
    {"mass", "kg", "freight mass, spread evenly over the floor", 0.0, 0.0, 1e6},
    {"density", "kg/m^3", "freight density", 1000.0, 0.0, 1e6, true},
    {"floor_length", "m", "floor length d8", 16.01, 0.0, 100.0, true},
    {"floor_width", "m", "floor width d9", 2.90, 0.0, 10.0, true},
    {"floor_height", "m", "underframe to floor d3", 0.265, 0.0, 5.0},
    {"max_height", "m", "largest freight height d4", 2.35, 0.0, 10.0, true},
};
inline constexpr ParamSpec kWheelsetSpecs[] = {
    {"mass", "kg", "wheelset mass with axle boxes", 1400.0, 0.0, 1e5, true},
    {"I_yaw", "kg m^2", "wheelset yaw inertia", 750.0, 0.0, 1e6, true},
};
inline constexpr std::string_view kVerticalModels[] = {"linear", "parabolic", "leaf"};
inline constexpr ChoiceSpec kVerticalChoices[] = {
    {"model", "vertical spring model at each axle box", kVerticalModels, "linear"},
};
inline constexpr ParamSpec kVerticalSpecs[] = {
    {"k", "N/m", "stiffness (linear) or first-stage stiffness (parabolic)", 1.0e6, 0.0, 1e10, true},
    {"c", "N s/m", "viscous damping", 5.0e3, 0.0, 1e8},
    {"k2", "N/m", "second-stage stiffness (parabolic) beyond the knee", 2.5e6, 0.0, 1e10, true},
    {"knee", "m", "deflection at which the second stage engages (parabolic)", 0.05, 0.0, 1.0, true},
    {"k_env", "N/m", "slope of the leaf envelopes (leaf, Fancher)", 1.0e6, 0.0, 1e10, true},
    {"F_c", "N", "half height of the leaf hysteresis band (leaf, Fancher)", 2000.0, 0.0, 1e7},
    {"beta", "m", "deflection over which the leaf force approaches its envelope (leaf, Fancher)", 0.003, 0.0, 1.0, true},
};
inline constexpr std::string_view kYesNo[] = {"no", "yes"};
// The link elements the wagon's Suspension carries (friction/element.hpp's names, all of them):
// one slider, up to four branches (k1_2, T0_2, ... k1_4, T0_4), a static breakout (T0s > T0, the
// kinetic limit), a progressive main spring (x_p), a continuum of sliders (spread, iwan) or a play
// in series with one slider (gap, clearance).
inline constexpr std::string_view kWagonElements[] = {"coulomb", "sliders:2", "sliders:3", "sliders:4", "two-level", "progressive", "iwan",
                                                      "clearance"};
inline constexpr ChoiceSpec kLinkChoices[] = {
    {"load_dependent", "T0 = mu N and k = N / pendulum_length from the actual vertical box load", kYesNo, "no"},
    {"element", "link element of the fit the section holds (when given, checked against the branches with T0_i > 0, T0s, x_p, spread and gap)",
     kWagonElements, "coulomb"},
};
inline constexpr ParamSpec kLinkLoadSpecs[] = {
    kLinkSpecs[0], kLinkSpecs[1], kLinkSpecs[2], kLinkSpecs[3],
    {"mu", "-", "friction coefficient of the load-dependent slider limit T0 = mu N", 0.06, 0.0, 2.0},
    {"pendulum_length", "m", "pendulum length of the load-dependent main spring k = N / l", 0.16, 0.0, 10.0, true},
    // Piotrowski's longitudinal model: further slider branches in parallel (T0 = 0: absent).
    {"k1_2", "N/m", "second branch series spring", 1.0e6, 0.0, 1e10, true},
    {"T0_2", "N", "second branch slider limit (0: no second branch)", 0.0, 0.0, 1e7},
    {"k1_3", "N/m", "third branch series spring", 1.0e6, 0.0, 1e10, true},
    {"T0_3", "N", "third branch slider limit (0: no third branch)", 0.0, 0.0, 1e7},
    {"k1_4", "N/m", "fourth branch series spring", 1.0e6, 0.0, 1e10, true},
    {"T0_4", "N", "fourth branch slider limit (0: no fourth branch)", 0.0, 0.0, 1e7},
    // The two-level and progressive elements (friction/element.hpp).
    {"T0s", "N", "static breakout force of the slider, T0 being the kinetic limit (0: no static peak, element two-level)", 0.0, 0.0, 1e7},
    {"x_p", "m", "progression length of the main spring k d (1 + (d / x_p)^2) (0: linear, element progressive)", 0.0, 0.0, 1e4},
    // The distributed-slider element (friction/masing.hpp), carried as kContinuumBranches branches.
    {"spread", "-", "spread of a slider continuum's slip displacements over T0 / k1 (1 +- spread) (0: one slider; element iwan, k1 and T0 "
                    "the continuum's)", 0.0, 0.0, 0.95},
    // The play (friction/clearance.hpp) in series with the spring and the one slider.
    {"gap", "m", "free travel of a play in series with the link's spring and slider, the damper across both (0: none; element clearance)",
     0.0, 0.0, 0.1},
};
// The slider continuum of the iwan element in the wagon: equal branches of k1 / n whose slip
// displacements are the midpoints of n equal parts of T0 / k1 (1 +- spread), summing to k1 and T0
// (Masing's loop of the continuum to O(1 / n^2) in its energy).
inline constexpr int kContinuumBranches = 16;
inline constexpr ParamSpec kImpactSpecs[] = {
    {"gap_lateral", "m", "lateral axle-guard clearance (dead band) each side", 0.02, 0.0, 1.0},
    {"gap_longitudinal", "m", "longitudinal axle-guard clearance each side", 0.02, 0.0, 1.0},
    {"k_stop", "N/m", "stiffness of the axle-guard stop", 5.0e7, 0.0, 1e12},
    {"c_stop", "N s/m", "damping of the axle-guard stop", 2.0e4, 0.0, 1e9},
};

inline constexpr ParamSpec kContactSpecs[] = {
    {"gauge", "m", "track gauge, 14 mm below the top of rail", 1.435, 1.0, 2.0, true},
    {"flange_back", "m", "flange-back spacing of the wheelset", 1.360, 1.0, 2.0, true},
    {"cant", "-", "rail inclination (tangent), 1:40 = 0.025", 0.025, 0.0, 0.2},
    {"r0", "m", "nominal rolling radius at the taping line", 0.46, 0.1, 1.0, true},
    {"mu", "-", "wheel-rail friction coefficient", 0.3, 0.0, 1.0},
    {"E", "Pa", "Young's modulus of wheel and rail steel", 2.1e11, 1e9, 1e13, true},
    {"nu", "-", "Poisson ratio of wheel and rail steel", 0.28, 0.0, 0.5},
    {"table_y_max", "m", "largest lateral wheelset displacement of the contact table", 0.014, 0.001, 0.05, true},
    {"table_step", "m", "grid step of the contact table", 1e-4, 1e-6, 0.005, true},
};
inline constexpr std::string_view kCreepLaws[] = {"she", "polach", "linear"};
inline constexpr std::string_view kNormalContacts[] = {"elastic", "rigid"};
inline constexpr ChoiceSpec kContactChoices[] = {
    {"creep_law", "creep-force law: Shen-Hedrick-Elkins saturation of Kalker's linear forces, Polach (with spin), or linear Kalker", kCreepLaws, "she"},
    {"normal_contact", "normal contact of the table: elastic (connected penetration patches, Hertz load sharing at the static wheel load) or rigid (one point per wheel)", kNormalContacts, "elastic"},
};

io::ParamSchema wagon_schema();
// The wagon's schema with only [contact] required: a contact set-up (params/manchester-a22.toml)
// or a whole wagon set, for the commands that need the contact alone.
io::ParamSchema contact_schema();

enum class VerticalModel { linear, parabolic, leaf };

// The axle boxes, in the suspension's order: wheelset 1 (leading, +x) left (+y) and right, then
// wheelset 2.
inline constexpr std::array<std::string_view, 4> kBoxes{"1L", "1R", "2L", "2R"};

struct LinkSet {
  LinkParams<double> main;                   // k, c and the first branch (k1, T0)
  std::vector<std::pair<double, double>> extra_branches;  // (k1, T0) of further branches
  double breakaway = 1;                      // -, two-level: a stuck branch breaks away at breakaway T0 (T0s / T0k)
  double x_p = std::numeric_limits<double>::infinity();  // m, progressive: the main spring k d (1 + (d / x_p)^2)
  double spread = 0;                         // -, iwan: main.k1, main.T0 are the continuum's (kContinuumBranches branches)
  double gap = 0;                            // m, clearance: free travel of a play in series (0: none)
  bool load_dependent = false;
  double mu = 0, pendulum_length = 0;
};

struct WagonParams {
  double body_mass, com_x, com_y, com_z, I_roll, I_pitch, I_yaw;
  double wheelbase, box_half_track, attachment_z, wheel_diameter;
  double freight_mass, freight_density, floor_length, floor_width, floor_height, max_height;
  double wheelset_mass, wheelset_I_yaw;
  VerticalModel vertical;
  double kz, cz, kz2, knee, k_env, F_c, beta;
  LinkSet lateral, longitudinal;  // the common sections [suspension.lateral], [suspension.longitudinal]
  // An axle box's own links (kBoxes order), where the file has its section ([suspension.lateral.2R]):
  // the common section's keys overridden by the box's. Absent: the box takes the common set.
  std::array<std::optional<LinkSet>, 4> lateral_box, longitudinal_box;
  const LinkSet& lateral_at(size_t i) const { return lateral_box[i] ? *lateral_box[i] : lateral; }
  const LinkSet& longitudinal_at(size_t i) const { return longitudinal_box[i] ? *longitudinal_box[i] : longitudinal; }
  double gap_lat, gap_long, k_stop, c_stop;
  double gauge, flange_back, rail_cant, r0, mu_wr, E, nu, table_y_max, table_step;
  std::string creep_law, normal_contact;
  static constexpr double g = kGravity;  // m/s^2
};

class Parameters {
 public:
  static Parameters read(const std::filesystem::path& path);
  static Parameters from(io::ParamFile file);
  const WagonParams& values() const { return v_; }
  WagonParams& values() { return v_; }
  const io::ParamFile& file() const { return file_; }

 private:
  io::ParamFile file_;
  WagonParams v_{};
};

}  // namespace uicfit::wagon
