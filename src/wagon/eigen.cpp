#include "wagon/eigen.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/param_spec.hpp"

namespace uicfit::wagon {

LinkLinearisation link_linearisation_named(const std::string& name) {
  if (name == "stuck") return LinkLinearisation::stuck;
  if (name == "slipping") return LinkLinearisation::slipping;
  throw Error("links: '" + name + "' is not one of stuck | slipping");
}

std::string to_string(LinkLinearisation l) { return l == LinkLinearisation::stuck ? "stuck" : "slipping"; }

namespace {
// The links about the centred state: anchors at zero deflection, every branch sticking; a sliding
// branch keeps its constant force T0 and adds no stiffness, which a sticking branch of zero k1 is.
Suspension linearised_links(const Suspension& base, LinkLinearisation links) {
  Suspension s = base;
  for (auto& b : s.boxes)
    for (LinkElement* el : {&b.lateral, &b.longitudinal})
      for (Branch& br : el->branches()) {
        br.mode = Phase::stick, br.s = 0.0;
        if (links == LinkLinearisation::slipping) br.k1 = 0.0;
      }
  return s;
}

RunSettings tangent_at(const RunSettings& base, double V) {
  RunSettings rs = base;
  rs.track = Track{};
  rs.speed = SpeedProfile::constant(V);
  rs.continue_from = nullptr;
  return rs;
}

// "d/dt body.y" -> the group the kinetic energy is counted in.
std::string group_of(const std::string& velocity_name) {
  static const std::map<std::string, std::string> g{
      {"d/dt body.x", "body longitudinal"}, {"d/dt body.y", "body lateral"}, {"d/dt body.z", "body bounce"},
      {"d/dt body.roll", "body roll"},      {"d/dt body.pitch", "body pitch"}, {"d/dt body.yaw", "body yaw"}};
  if (auto it = g.find(velocity_name); it != g.end()) return it->second;
  return "wheelsets";
}

Mode make_mode(std::complex<double> lambda, const Eigen::VectorXcd& v, const std::vector<std::string>& names,
               const std::vector<double>& inertia) {
  Mode m;
  m.lambda = lambda;
  m.frequency_hz = std::abs(lambda.imag()) / (2 * std::numbers::pi);
  m.damping_ratio = std::abs(lambda) > 0 ? -lambda.real() / std::abs(lambda) : 0.0;
  m.neutral = std::abs(lambda) < 1e-6;
  std::map<std::string, double> energy;
  double total = 0, best = -1;
  for (size_t i = 0; i < names.size(); ++i) {
    if (inertia[i] <= 0) continue;
    const double e = inertia[i] * std::norm(v[static_cast<Eigen::Index>(i)]);
    energy[group_of(names[i])] += e;
    total += e;
    if (e > best) best = e, m.dominant = names[i].substr(5);  // drop "d/dt "
  }
  m.share = total > 0 ? best / total : 0.0;
  if (m.neutral || total <= 0) {
    m.name = "neutral";
    return m;
  }
  std::vector<std::pair<double, std::string>> groups;
  for (const auto& [g, e] : energy) groups.emplace_back(e / total, g);
  std::sort(groups.rbegin(), groups.rend());
  auto label = [&](const std::string& g) {
    if (g != "wheelsets") return g;
    auto at = [&](const std::string& n) {
      const auto it = std::find(names.begin(), names.end(), n);
      return v[static_cast<Eigen::Index>(it - names.begin())];
    };
    const double phase = std::real(at("ws1.y") * std::conj(at("ws2.y")));
    return std::string(m.frequency_hz > 0 ? "wheelset kinematic" : "wheelset creep") + (phase >= 0 ? " (in phase)" : " (anti-phase)");
  };
  m.name = label(groups[0].second);
  if (groups.size() > 1 && groups[1].first > 0.25) m.name += " + " + label(groups[1].second);
  if (m.frequency_hz == 0) m.name += ", aperiodic";
  return m;
}
}  // namespace

Eigen::MatrixXd system_matrix(const FreightWagon& w, const RunSettings& base, double V, LinkLinearisation links) {
  if (!(V > 0)) throw Error("eigen: the speed must be > 0");
  return w.jacobian(tangent_at(base, V), linearised_links(w.suspension(), links), w.centred_state(), 0.0);
}

EigenPoint modes_at(const FreightWagon& w, const RunSettings& base, double V, LinkLinearisation links) {
  const Eigen::MatrixXd A = system_matrix(w, base, V, links);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, true);
  if (es.info() != Eigen::Success)
    throw NumericalError("eigen: the eigenvalue solver did not converge at " + format_double(V * 3.6) + " km/h");
  const auto names = w.state_names();
  const auto inertia = w.state_inertia();
  EigenPoint P;
  P.speed_kmh = V * 3.6;
  P.max_real = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const std::complex<double> l = es.eigenvalues()[i];
    if (l.imag() < 0) continue;  // one of each conjugate pair
    P.modes.push_back(make_mode(l, es.eigenvectors().col(i), names, inertia));
    if (!P.modes.back().neutral) P.max_real = std::max(P.max_real, l.real());
  }
  std::sort(P.modes.begin(), P.modes.end(), [](const Mode& a, const Mode& b) {
    return a.frequency_hz != b.frequency_hz ? a.frequency_hz < b.frequency_hz : a.lambda.real() > b.lambda.real();
  });
  return P;
}

const Mode* least_damped(const EigenPoint& P) {
  const Mode* best = nullptr;
  for (const Mode& m : P.modes)
    if (!m.neutral && (!best || m.lambda.real() > best->lambda.real())) best = &m;
  return best;
}

namespace {
const Mode& least_damped_or_throw(const EigenPoint& P) {
  const Mode* best = least_damped(P);
  if (!best) throw NumericalError("eigen: no mode at " + format_double(P.speed_kmh) + " km/h");
  return *best;
}
}  // namespace

namespace {
EigenResult eigen_points(const FreightWagon& w, const RunSettings& base, const EigenSettings& s,
                         const std::function<void(const std::string&)>& progress) {
  if (!(s.from_kmh > 0 && s.to_kmh > s.from_kmh && s.step_kmh > 0))
    throw Error("eigen: need 0 < --from < --to and --step > 0 (km/h)");
  EigenResult R;
  const auto n = static_cast<int>(std::floor((s.to_kmh - s.from_kmh) / s.step_kmh + 1e-9));
  for (int i = 0; i <= n; ++i) {
    const double v = s.from_kmh + i * s.step_kmh;
    R.points.push_back(modes_at(w, base, v / 3.6, s.links));
    if (progress) {
      const Mode& m = least_damped_or_throw(R.points.back());
      // The project's printed form (4 significant digits), not the round-trip decimal of the files.
      progress(num::plain(v, 4) + " km/h: least damped " + m.name + ", " + num::with_unit(m.frequency_hz, "Hz", 4) + ", sigma " +
               num::with_unit(m.lambda.real(), "1/s", 4));
    }
  }
  if (R.points.front().max_real > 0) {
    R.verdict = "unstable already at " + num::plain(s.from_kmh, 4) + " km/h (" + least_damped_or_throw(R.points.front()).name + ")";
    return R;
  }
  for (size_t i = 1; i < R.points.size(); ++i) {
    if (R.points[i].max_real <= 0) continue;
    double lo = R.points[i - 1].speed_kmh, hi = R.points[i].speed_kmh;
    while (hi - lo > 0.01) {
      const double mid = 0.5 * (lo + hi);
      (modes_at(w, base, mid / 3.6, s.links).max_real > 0 ? hi : lo) = mid;
    }
    R.critical_kmh = 0.5 * (lo + hi);
    R.critical_mode = least_damped_or_throw(modes_at(w, base, *R.critical_kmh / 3.6, s.links));
    char line[200];
    std::snprintf(line, sizeof line, "linear critical speed %.2f km/h: %s at %.2f Hz (links %s)", *R.critical_kmh,
                  R.critical_mode->name.c_str(), R.critical_mode->frequency_hz, to_string(s.links).c_str());
    R.verdict = line;
    return R;
  }
  R.verdict = "every mode is damped from " + num::plain(s.from_kmh, 4) + " to " + num::plain(s.to_kmh, 4) + " km/h (links " +
              to_string(s.links) + ")";
  return R;
}
}  // namespace

EigenResult eigen_study(const FreightWagon& w, const RunSettings& base, const EigenSettings& s,
                        const std::function<void(const std::string&)>& progress) {
  EigenResult R = eigen_points(w, base, s, progress);
  // A play is open at the centred state: small motions inside it see no link stiffness, so the
  // linearisation carries those links' dampers only, which the verdict says.
  bool play = false;
  for (const auto& b : w.suspension().boxes) play = play || b.lateral.has_play() || b.longitudinal.has_play();
  if (play) R.verdict += "; the links with a play (gap > 0, element clearance) are open at the centred state: only their dampers are linearised";
  return R;
}

}  // namespace uicfit::wagon
