#include "friction/element.hpp"

#include <array>
#include <charconv>
#include <cmath>

#include "friction/uic_link.hpp"

namespace uicfit {

namespace {
constexpr std::array<std::string_view, kMaxSliders> kK1Names = {"k1", "k1_2", "k1_3", "k1_4"};
constexpr std::array<std::string_view, kMaxSliders> kT0Names = {"T0", "T0_2", "T0_3", "T0_4"};
constexpr std::array<std::string_view, kMaxSliders> kK1Docs = {
    "series spring of branch 1, the branch that breaks away first (smallest T0 / k1)", "series spring of branch 2",
    "series spring of branch 3", "series spring of branch 4"};
constexpr std::array<std::string_view, kMaxSliders> kT0Docs = {"slider limit of branch 1", "slider limit of branch 2",
                                                               "slider limit of branch 3", "slider limit of branch 4"};
const ParamSpec& k_spec() { return kLinkSpecs[0]; }
const ParamSpec& c_spec() { return kLinkSpecs[3]; }
}  // namespace

Element Element::parse(const std::string& name) {
  if (name == "coulomb") return {ElementKind::coulomb, 1};
  if (name == "two-level") return {ElementKind::two_level, 1};
  if (name == "progressive") return {ElementKind::progressive, 1};
  if (name == "iwan") return {ElementKind::iwan, 1};
  if (name == "clearance") return {ElementKind::clearance, 1};
  if (name.rfind("sliders:", 0) == 0) {
    int n = 0;
    const char* b = name.data() + 8;
    const auto [end, ec] = std::from_chars(b, name.data() + name.size(), n);
    if (ec == std::errc() && end == name.data() + name.size() && n >= 2 && n <= kMaxSliders) return {ElementKind::sliders, n};
    throw Error("element '" + name + "': expected sliders:N with N from 2 to " + std::to_string(kMaxSliders));
  }
  throw Error("element '" + name + "': expected " + element_names());
}

std::string element_names() { return "coulomb | sliders:N (N = 2 to " + std::to_string(kMaxSliders) + ") | two-level | progressive | iwan | clearance"; }

std::string Element::name() const {
  switch (kind) {
    case ElementKind::coulomb: return "coulomb";
    case ElementKind::sliders: return "sliders:" + std::to_string(branches);
    case ElementKind::two_level: return "two-level";
    case ElementKind::progressive: return "progressive";
    case ElementKind::iwan: return "iwan";
    case ElementKind::clearance: return "clearance";
  }
  return "";
}

std::vector<ParamSpec> Element::specs() const {
  switch (kind) {
    case ElementKind::coulomb: return {kLinkSpecs[0], kLinkSpecs[1], kLinkSpecs[2], kLinkSpecs[3]};
    case ElementKind::sliders: {
      std::vector<ParamSpec> s{k_spec()};
      for (int b = 0; b < branches; ++b) {
        s.push_back({kK1Names[b], "N/m", kK1Docs[b], kLinkSpecs[1].default_value / (1 << b), 0.0, 1e10, true});
        s.push_back({kT0Names[b], "N", kT0Docs[b], kLinkSpecs[2].default_value * (b + 1), 0.0, 1e7, true});
      }
      s.push_back(c_spec());
      return s;
    }
    case ElementKind::two_level:
      return {k_spec(), kLinkSpecs[1],
              {"T0s", "N", "static breakout force of the slider (>= T0k)", 3600.0, 0.0, 1e7, true},
              {"T0k", "N", "kinetic (sliding) limit of the slider", 3000.0, 0.0, 1e7, true}, c_spec()};
    case ElementKind::progressive:
      return {k_spec(), kLinkSpecs[1], kLinkSpecs[2], c_spec(),
              {"x_p", "m", "progression length of the main spring k x (1 + (x / x_p)^2); large: linear", 0.05, 0.0, 1e4, true}};
    case ElementKind::iwan:
      return {k_spec(),
              {"k1", "N/m", "stiffness of the slider continuum while every element sticks (iwan)", kLinkSpecs[1].default_value, 0.0, 1e10, true},
              {"T0", "N", "force of the slider continuum when every element slips (iwan)", kLinkSpecs[2].default_value, 0.0, 1e7, true},
              c_spec(),
              {"spread", "-", "spread of the continuum's slip displacements over T0 / k1 (1 +- spread): 0 slips all at once "
                              "(coulomb's sharp loop), towards 1 the stick stiffness fades from zero displacement (a rounded loop)",
               0.5, 0.0, 0.95, true}};
    case ElementKind::clearance:
      return {k_spec(), kLinkSpecs[1], kLinkSpecs[2], c_spec(),
              {"gap", "m", "free travel of a play in series with the link's spring and slider (the force is the damper's alone while "
                           "the play is open; the loop is coulomb's at the amplitude less half the gap); 0: coulomb's link",
               1e-3, 0.0, 0.1}};
  }
  return {};
}

std::vector<double> Element::start_from_coulomb(const std::array<double, 4>& q, double x0, int v) const {
  const auto [k, k1, T0, c] = q;
  switch (kind) {
    case ElementKind::coulomb: return {k, k1, T0, c};
    case ElementKind::two_level: return {k, k1, T0 * (v == 0 ? 1.05 : 1.3), T0, c};
    case ElementKind::sliders: {
      const int N = branches;
      if (v == 2) {
        // Coulomb embedded: its branch first, the others a hundredth of its spring with radii 2,
        // 3, ... times its own, so that the start costs what coulomb's optimum does.
        std::vector<double> p{k, k1, T0};
        for (int b = 1; b < N; ++b) p.push_back(0.01 * k1), p.push_back(0.01 * k1 * (T0 / k1) * (1 + b));
        p.push_back(c);
        return p;
      }
      const double spread = 0.5;  // radii from (1 - spread) to (1 + spread) of coulomb's
      // Coulomb's slip stiffness lies between the element's k (every branch slipping) and k plus
      // the later branches' k1 (the first slipping alone): the later starts take k lower.
      const double k_start = v == 0 ? k : 0.6 * k;
      std::vector<double> p{k_start};
      double wsum = 0;
      for (int b = 0; b < N; ++b) wsum += 1.0 / (1 + b);
      for (int b = 0; b < N; ++b) {
        // Radii T0_b / k1_b about coulomb's: linear over +-spread for two branches; geometric
        // from 0.3 to 2.5 times for more, whose branches must span the whole decay.
        const double u = static_cast<double>(b) / std::max(N - 1, 1);
        const double share = (1.0 / (1 + b)) / wsum,
                     r = (T0 / k1) * (N == 2 ? 1 - spread + 2 * spread * u : 0.3 * std::pow(2.5 / 0.3, u));
        p.push_back(share * (k1 + k - k_start)), p.push_back(share * (k1 + k - k_start) * r);
      }
      // The slip force at full slip is sum T0_b; rescale the limits to coulomb's T0.
      double t = 0;
      for (int b = 0; b < N; ++b) t += p[2 + 2 * b];
      for (int b = 0; b < N; ++b) p[2 + 2 * b] *= T0 / t;
      p.push_back(c);
      return p;
    }
    case ElementKind::iwan: return {k, k1, T0, c, v == 0 ? 0.5 : 0.1};  // a rounded loop, or nearly coulomb's
    case ElementKind::clearance: {
      // Coulomb's fit of a record with play sees the play as stick travel (its r = T0 / k1 about the
      // link's own plus half the gap) and lends its damper the lag the play puts into the loop (on
      // a record of the independent simulator: c 21 times the truth, T0 two thirds of it). Plays
      // of 1 and 1/2 of that r with k1 stiffened to keep the sum, with coulomb's damper and slider
      // or with the lag given back to the slider (c / 20, T0 1.5 and 1.25 times); and nearly none.
      struct Variant {
        double gap_share, c_share, T0_share;
      };
      constexpr Variant var[] = {{1.0, 1.0, 1.0}, {0.05, 1.0, 1.0}, {1.0, 0.05, 1.5}, {0.5, 0.05, 1.25}};
      const double r = T0 / k1, g = r * var[v].gap_share, T0v = T0 * var[v].T0_share;
      return {k, T0v / std::max(r - g / 2, 0.1 * r), T0v, c * var[v].c_share, g};
    }
    case ElementKind::progressive: {
      // A spring stiffening by a third (v = 0) or by 1 % (v = 1) at the release displacement.
      const double xp = std::max(std::abs(x0), 1e-4) * (v == 0 ? std::sqrt(3.0) : 10.0);
      return {k, k1, T0, c, xp};
    }
  }
  throw Error("element " + name() + ": no start values");
}

// Sliders with three or four branches also start from coulomb embedded (v = 2); clearance from four plays.
int Element::start_count() const {
  if (kind == ElementKind::clearance) return 4;
  return kind == ElementKind::coulomb ? 1 : kind == ElementKind::sliders && branches > 2 ? 3 : 2;
}

LinkParams<double> Element::lumped(std::span<const double> p) const {
  switch (kind) {
    case ElementKind::coulomb: return {p[0], p[1], p[2], p[3]};
    case ElementKind::two_level: return {p[0], p[1], p[3], p[4]};
    case ElementKind::progressive:
    case ElementKind::iwan:
    case ElementKind::clearance: return {p[0], p[1], p[2], p[3]};
    case ElementKind::sliders: break;
  }
  LinkParams<double> L{p[0], 0, 0, p.back()};
  for (int b = 0; b < branches; ++b) L.k1 += p[1 + 2 * b], L.T0 += p[2 + 2 * b];
  return L;
}

std::span<const ParamSpec> element_family_specs() {
  static const std::vector<ParamSpec> all = [] {
    std::vector<ParamSpec> v;
    for (const char* name : {"coulomb", "sliders:4", "two-level", "progressive", "iwan", "clearance"})
      for (const ParamSpec& s : Element::parse(name).specs())
        if (!find_spec(v, s.name)) v.push_back(s);
    return v;
  }();
  return all;
}

namespace {
// The first sliders branch b (1 ...) whose radius T0_b / k1_b does not exceed branch b - 1's; 0 when
// the radii increase.
int first_unordered_branch(std::span<const double> p, int branches) {
  for (int b = 1; b < branches; ++b)
    if (!(p[2 + 2 * b] / p[1 + 2 * b] > p[2 * b] / p[2 * b - 1])) return b;
  return 0;
}
}  // namespace

bool Element::ordered(std::span<const double> p) const {
  if (kind == ElementKind::sliders) return first_unordered_branch(p, branches) == 0;
  return kind != ElementKind::two_level || p[2] >= p[3];
}

void Element::check(std::span<const double> p) const {
  const auto s = specs();
  if (p.size() != s.size())
    throw Error("element " + name() + ": expected " + std::to_string(s.size()) + " parameters, got " + std::to_string(p.size()));
  for (size_t i = 0; i < s.size(); ++i)
    if (!s[i].admits(p[i]))
      throw Error("element " + name() + ": " + std::string(s[i].name) + " = " + format_double(p[i]) + " " + std::string(s[i].unit) +
                  " is outside " + s[i].range_text());
  if (const int b = kind == ElementKind::sliders ? first_unordered_branch(p, branches) : 0; b > 0) {
    const double r_prev = p[2 * b] / p[2 * b - 1], r = p[2 + 2 * b] / p[1 + 2 * b];
    throw Error("element " + name() + ": " + std::string(kT0Names[b]) + " / " + std::string(kK1Names[b]) + " = " + format_double(r) +
                " m must exceed branch " + std::to_string(b) + "'s " + format_double(r_prev) +
                " m (the branches are labelled in the order they break away)");
  }
  if (kind == ElementKind::two_level && !(p[2] >= p[3]))
    throw Error("element two-level: T0s = " + format_double(p[2]) + " N must be at least T0k = " + format_double(p[3]) + " N");
}

}  // namespace uicfit
