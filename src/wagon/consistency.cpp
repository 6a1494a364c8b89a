#include "wagon/consistency.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/format.hpp"
#include "wagon/freight.hpp"
#include "wagon/freight_wagon.hpp"

namespace uicfit::wagon {

namespace {

const ParamSpec& spec(std::string_view name) {
  const ParamSpec* s = find_spec(kConsistencySpecs, name);
  if (!s) throw std::logic_error("no consistency check named " + std::string(name));
  return *s;
}

std::string pct(double fraction) { return num::plain(100 * fraction, 3) + " %"; }

// The value against its law: within the tolerance, or how far and which way.
Finding against_law(const std::string& key, double value, double law, const std::string& law_name, const std::string& law_numbers,
                    std::string_view unit) {
  const double tol = spec("link_law_tolerance").default_value, rel = value / law - 1;
  return {key + " against " + law_name, num::shown(value, unit, 4), num::shown(law, unit, 4) + " = " + law_numbers, std::abs(rel) > tol,
          pct(std::abs(rel)) + (rel < 0 ? " below" : " above") + " the set's own law (tolerance " + pct(tol) + ")"};
}

// The two laws of one direction's link at the static box load N.
void check_link(ConsistencyReport& R, const std::string& dir, const LinkSet& L, double N) {
  const std::string sec = "suspension." + dir;
  if (L.load_dependent) {
    R.findings.push_back({sec + " laws", "load_dependent = \"yes\"", "k = N / l, T0 = mu N", false,
                          "the running wagon takes k and the slider limits from the box load: the laws hold by construction"});
    return;
  }
  const double l = L.pendulum_length, mu = L.mu;
  const std::string Ntext = num::shown(N, "N", 4);
  R.findings.push_back(against_law(sec + ".k", L.main.k, N / l, "N / pendulum_length", Ntext + " / " + num::shown(l, "m", 4), "N/m"));
  // The wagon's law is on the first branch (a load-dependent link scales the further branches with it).
  if (mu > 0) R.findings.push_back(against_law(sec + ".T0", L.main.T0, mu * N, "mu N", num::plain(mu, 4) + " x " + Ntext, "N"));
}

Finding in_range(const std::string& what, double v, std::string_view name, const std::string& how) {
  const ParamSpec& s = spec(name);
  const bool ok = s.admits(v);
  const std::string unit(s.unit);
  const auto show = [&](double x) { return unit == "-" ? pct(x) : num::shown(x, unit, 4); };
  return {what, show(v), show(s.min) + " to " + show(s.max), !ok, how + (ok ? "" : ": outside the stated range (" + std::string(s.doc) + ")")};
}

void check_damping(ConsistencyReport& R, const FreightWagon& w, const StaticState& S, double N) {
  const WagonParams& p = w.params();
  const double m_b = N / WagonParams::g;
  // The wagon's vertical spring's tangent stiffness at the static deflection (the parabolic
  // spring's second stage once loaded past its knee).
  const double delta = std::accumulate(S.deflection.begin(), S.deflection.end(), 0.0) / 4;
  const double kt = w.suspension().vertical.loading_slope(delta);
  R.findings.push_back(in_range("suspension.vertical.c as a damping ratio", p.cz / (2 * std::sqrt(kt * m_b)), "vertical_damping_ratio",
                                "c_z / (2 sqrt(k_t m_b)) with k_t = " + num::shown(kt, "N/m", 4) + " at the static deflection " +
                                    num::shown(delta, "m", 3) + ", m_b = " + num::shown(m_b, "kg", 4)));
  for (auto [dir, L] : {std::pair<const char*, const LinkSet*>{"lateral", &p.lateral}, {"longitudinal", &p.longitudinal}}) {
    double k1 = L->main.k1;
    for (const auto& b : L->extra_branches) k1 += b.first;
    R.findings.push_back(in_range(std::string("suspension.") + dir + ".c as a damping ratio", L->main.c / (2 * std::sqrt((L->main.k + k1) * m_b)),
                                  "link_damping_ratio", "c / (2 sqrt((k + k1) m_b)) in stick"));
  }
}

// I_a + I_b >= I_c for every permutation: the principal moments of any rigid body (and a radius of
// gyration no larger than the body's half diagonal in that plane).
void check_inertia(ConsistencyReport& R, const std::string& who, const Inertia& I, const WagonParams& p) {
  const double H = p.floor_height + p.max_height;  // m, the body's height above the underframe (to the freight's largest height)
  const std::array<double, 3> Im = {I.I_roll, I.I_pitch, I.I_yaw};
  const char* names[] = {"I_roll", "I_pitch", "I_yaw"};
  for (int c = 0; c < 3; ++c) {
    const int a = (c + 1) % 3, b = (c + 2) % 3;
    const bool ok = Im[a] + Im[b] >= Im[c] * (1 - 1e-12);
    R.findings.push_back({who + " " + names[a] + " + " + names[b] + " >= " + names[c], num::shown(Im[a] + Im[b], "kg m^2", 4),
                          ">= " + num::shown(Im[c], "kg m^2", 4), !ok,
                          ok ? "" : "no rigid body has these principal moments (the sum of two is at least the third)"});
  }
  // Half diagonals of the planes normal to the roll, pitch and yaw axes.
  const double hx = 0.5 * p.floor_length, hy = 0.5 * p.floor_width, hz = std::max(I.com[2], H - I.com[2]);
  const std::array<double, 3> reach = {std::hypot(hy, hz), std::hypot(hx, hz), std::hypot(hx, hy)};
  for (int c = 0; c < 3; ++c) {
    const double r = std::sqrt(Im[c] / I.mass);
    const bool ok = r <= reach[c];
    R.findings.push_back({who + " radius of gyration sqrt(" + names[c] + " / m)", num::shown(r, "m", 3), "<= " + num::shown(reach[c], "m", 3), !ok,
                          ok ? "" : "larger than the farthest point of the body from its centre of mass"});
  }
}

void check_masses(ConsistencyReport& R, const FreightWagon& w, const StaticState& S) {
  const WagonParams& p = w.params();
  check_inertia(R, "car body", loaded_inertia(p, 0, p.freight_density), p);
  if (p.freight_mass > 0) check_inertia(R, "loaded body", w.body().inertia(), p);
  const double H = p.floor_height + p.max_height;
  const bool inside = p.com_x >= 0 && p.com_x <= p.floor_length && p.com_y >= 0 && p.com_y <= p.floor_width && p.com_z >= 0 && p.com_z <= H;
  R.findings.push_back({"car body centre of mass inside the body", "(" + num::plain(p.com_x, 4) + ", " + num::plain(p.com_y, 4) + ", " + num::plain(p.com_z, 4) + ") m",
                        "within the floor " + num::plain(p.floor_length, 4) + " x " + num::plain(p.floor_width, 4) + " m and " + num::plain(H, 3) + " m high",
                        !inside, inside ? "" : "outside the body"});
  const double Qmin = *std::min_element(S.wheel_load.begin(), S.wheel_load.begin() + 4);  // the four wheels
  R.findings.push_back({"every wheel loaded at rest", num::shown(Qmin, "N", 4) + " (smallest Q)", "> 0", !(Qmin > 0), Qmin > 0 ? "" : "a wheel lifts at rest"});
  const double axle = (p.body_mass + p.freight_mass) / 2 + p.wheelset_mass;
  R.findings.push_back(in_range("axle load", axle, "axle_load", "(body + freight) / 2 + wheelset"));
  R.findings.push_back(in_range("freight.mass", p.freight_mass, "payload", "the payload"));
  const double tare = p.body_mass + 2 * p.wheelset_mass;
  R.findings.push_back(in_range("tare (carbody.mass + 2 wheelset.mass)", tare, "tare", "beside the analogue's 16.3 t"));
}

}  // namespace

size_t ConsistencyReport::warnings() const {
  return static_cast<size_t>(std::count_if(findings.begin(), findings.end(), [](const Finding& f) { return f.warning; }));
}

ConsistencyReport check_consistency(const Parameters& P) {
  const WagonParams& p = P.values();
  ConsistencyReport R;
  const FreightWagon w(P);
  const StaticState S = w.static_equilibrium();
  R.box_load_N = std::accumulate(S.box_load.begin(), S.box_load.end(), 0.0) / 4;
  R.total_mass_kg = p.body_mass + p.freight_mass + 2 * p.wheelset_mass;
  check_link(R, "lateral", p.lateral, R.box_load_N);
  check_link(R, "longitudinal", p.longitudinal, R.box_load_N);
  // An axle box's own link, held to the same laws at that box's static load.
  for (size_t i = 0; i < kBoxes.size(); ++i)
    for (auto [dir, L] : {std::pair{"lateral", &p.lateral_box[i]}, std::pair{"longitudinal", &p.longitudinal_box[i]}})
      if (*L) check_link(R, std::string(dir) + "." + std::string(kBoxes[i]), **L, S.box_load[i]);
  check_damping(R, w, S, R.box_load_N);
  check_masses(R, w, S);
  return R;
}

double static_box_load(const io::ParamFile& f, const io::ParamSchema& schema) {
  return (f.get_or_default(schema, "carbody", "mass") + f.get_or_default(schema, "freight", "mass")) / 4 * WagonParams::g;
}

std::vector<std::pair<std::string, double>> scale_link_with_load(io::ParamFile& f, const std::string& slot, double ratio) {
  std::vector<std::pair<std::string, double>> changed;
  for (const char* key : {"k", "k1", "T0", "c", "k1_2", "T0_2", "k1_3", "T0_3", "k1_4", "T0_4", "T0s"}) {
    const auto old = f.get(slot, key);
    if (!old || *old == 0) continue;
    f.set(slot, key, *old * ratio);
    changed.push_back({key, *old});
  }
  return changed;
}

std::vector<std::string> warning_lines(const ConsistencyReport& R) {
  std::vector<std::string> out;
  for (const auto& f : R.findings)
    if (f.warning) out.push_back(f.check + ": " + f.value + " against " + f.expected + ": " + f.detail);
  return out;
}

}  // namespace uicfit::wagon
