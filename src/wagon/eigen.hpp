#pragma once
// Linear stability of the running wagon. About the centred state on tangent track at speed V the
// running equations y' = f(y) are linearised, x' = A(V) x, with A = df/dy from forward-mode
// automatic differentiation through the whole model (the contact table's slopes, Hertz and Kalker
// at the static load, the creep law's tangent, the links, the body). The links are held
//   stuck:    every slider branch sticks, a spring k1 beside the main spring k, or
//   slipping: the sliders slide, their force T0 constant, so only k and c remain.
// An eigenvalue lambda = sigma + i omega of A is a mode: frequency omega / 2 pi, damping ratio
// zeta = -sigma / |lambda|. Its name comes from the coordinates that hold most of its kinetic
// energy sum m_k |v_k|^2 / 2 (v the velocity part of the eigenvector): body lateral, roll, yaw,
// bounce, pitch, longitudinal, or the wheelsets (in phase or anti-phase, by the sign of
// Re(v_1 conj v_2) of their lateral motion). A neutral mode (|lambda| < 1e-6 /s, e.g. the leaf
// spring's force memory) is listed but never decides stability.
// The linear critical speed is the lowest speed at which the largest sigma of the other modes
// crosses zero: found on the speed grid, then by bisection to 0.01 km/h.
#include <complex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "wagon/freight_wagon.hpp"

namespace uicfit::wagon {

enum class LinkLinearisation { stuck, slipping };
LinkLinearisation link_linearisation_named(const std::string& name);  // "stuck" | "slipping"
std::string to_string(LinkLinearisation l);

struct Mode {
  std::complex<double> lambda;  // 1/s
  double frequency_hz = 0;      // omega / 2 pi (>= 0: one of each conjugate pair)
  double damping_ratio = 0;     // -sigma / |lambda|
  std::string name;
  std::string dominant;         // coordinate with the largest kinetic energy share
  double share = 0;             // that share (0..1)
  bool neutral = false;
};

struct EigenPoint {
  double speed_kmh = 0;
  std::vector<Mode> modes;      // sorted by frequency
  double max_real = 0;          // 1/s, largest sigma of the non-neutral modes
};

struct EigenSettings {
  double from_kmh = 20, to_kmh = 200, step_kmh = 5;  // km/h
  LinkLinearisation links = LinkLinearisation::stuck;
};

struct EigenResult {
  std::vector<EigenPoint> points;
  std::optional<double> critical_kmh;   // linear critical speed
  std::optional<Mode> critical_mode;    // the mode that crosses, at the critical speed
  std::string verdict;
};

// The wagon's modes at speed V (m/s) about the centred state, for the running settings base
// (contact table and law; its track and speed are replaced by tangent track at V).
EigenPoint modes_at(const FreightWagon& w, const RunSettings& base, double V, LinkLinearisation links);
// The non-neutral mode with the largest real part; null when every mode is neutral.
const Mode* least_damped(const EigenPoint& P);
// The system matrix A itself (for tests and other analyses).
Eigen::MatrixXd system_matrix(const FreightWagon& w, const RunSettings& base, double V, LinkLinearisation links);

// progress(message) after each speed.
EigenResult eigen_study(const FreightWagon& w, const RunSettings& base, const EigenSettings& s,
                        const std::function<void(const std::string&)>& progress = {});

}  // namespace uicfit::wagon
