#pragma once
// The family of link elements (issue #30), each declared once: its name as the CLI and the files
// write it, its parameters (name, unit, doc, default, bounds: ParamSpec), the constraints that
// make its parameters identifiable, and its exact decay solution.
//
//   coulomb       k, k1, T0, c                     the seed's element (uic_link.hpp)
//   sliders:N     k, k1, T0, k1_2, T0_2, ..., c    N = 2..4 spring-slider branches (iwan.hpp),
//                                                  labelled by r_i = T0_i / k1_i increasing; branch 1
//                                                  keeps coulomb's names, as the wagon's files do
//   two-level     k, k1, T0s, T0k, c               static breakout T0s >= kinetic limit T0k: a
//                                                  sticking branch breaks away at T0s and slides
//                                                  at T0k (rig_exact.hpp's breakaway ratio)
//   progressive   k, k1, T0, c, x_p                the main spring k x (1 + (x / x_p)^2), one slider
//                                                  (progressive.hpp: the pieces integrated)
//   iwan          k, k1, T0, c, spread             Iwan's continuum of sliders, slip displacements
//                                                  spread evenly over T0 / k1 (1 +- spread): a
//                                                  rounded loop by Masing's rules (masing.hpp;
//                                                  decays integrated)
//   clearance     k, k1, T0, c, gap                coulomb's link behind a play of free travel gap
//                                                  (clearance.hpp: the play operator, decays
//                                                  integrated)
//
// Each richer element nests coulomb (one branch; T0s = T0k; x_p -> infinity; gap 0), which the element
// choice's likelihood-ratio test uses (fit/model_selection.hpp; iwan at spread 0, clearance at gap 0). Adding an element: a
// kind, its declaration, start values and lumped branch in element.cpp, its cases in sample_decay,
// sample_forced and decay_states below; the fitter, the files and the pages take it from there.
//
// Every element is fitted (fit --element), written to the files, drawn, and carried by the
// wagon's link (wagon/suspension.hpp).
#include <algorithm>
#include <array>
#include <span>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "common/param_spec.hpp"
#include "friction/clearance.hpp"
#include "friction/iwan.hpp"
#include "friction/masing.hpp"
#include "friction/progressive.hpp"
#include "friction/rig_exact.hpp"

namespace uicfit {

enum class ElementKind { coulomb, sliders, two_level, progressive, iwan, clearance };

inline constexpr int kMaxSliders = 4;

struct Element {
  ElementKind kind = ElementKind::coulomb;
  int branches = 1;  // sliders:N

  // "coulomb", "sliders:N" (N = 2..4), "two-level", "progressive", "iwan", "clearance"; Error naming what is expected.
  static Element parse(const std::string& name);
  std::string name() const;
  // The parameters in their order (every element's vector of values follows it).
  std::vector<ParamSpec> specs() const;
  size_t size() const { return specs().size(); }
  bool nests_coulomb() const { return kind != ElementKind::coulomb; }
  // The constraints beyond each parameter's bounds: Error naming the parameter. sliders: r_i
  // increasing; two-level: T0s >= T0k.
  void check(std::span<const double> p) const;
  // The order constraints alone (sliders' radii increasing, two-level's T0s >= T0k), as check's.
  bool ordered(std::span<const double> p) const;
  // Start values from the coulomb solution q = (k, k1, T0, c) (SI) of a decay released at x0 (m),
  // variant v of start_count(): the branches share k1 and T0 so that the stuck stiffness and the
  // full slip force are coulomb's, their radii spread about coulomb's T0 / k1; the progression
  // length a few release displacements.
  std::vector<double> start_from_coulomb(const std::array<double, 4>& q, double x0, int v) const;
  int start_count() const;
  // The element as one branch, for the stick period and the loops' stored-energy check: the stuck
  // stiffness k + sum k1 and the full slip force (sliders: sum T0; two-level: the kinetic limit).
  LinkParams<double> lumped(std::span<const double> p) const;
};

// Every element's name, for help texts.
std::string element_names();

// The names a parameter file's `element` key takes, and that key's declaration.
inline constexpr std::string_view kElementFileNames[] = {"coulomb", "sliders:2", "sliders:3", "sliders:4", "two-level", "progressive", "iwan", "clearance"};
inline constexpr ChoiceSpec kElementChoice = {"element", "link element whose parameters the section holds (friction/element.hpp)",
                                              kElementFileNames, "coulomb"};
// The union of every element's parameters (coulomb's first), each once: the keys of a fit's
// parameter file.
std::span<const ParamSpec> element_family_specs();

// An integrated element's decay (progressive.hpp, masing.hpp, clearance.hpp) at the samples in order, its solution
// advanced from one to the next; x0 while held.
template <class T, class Solution, class Out>
void sample_integrated(Solution& sol, const char* name, const T& x0, const T& t_rel, std::span<const double> t, Out&& out) {
  T at(0.0);  // time since the release of the solution's state
  for (size_t i = 0; i < t.size(); ++i) {
    const T tau = T(t[i]) - t_rel;
    if (!(value_of(tau) > 0)) {
      out(i, x0);
      continue;
    }
    if (value_of(tau) < value_of(at)) throw Error(std::string("element ") + name + ": the sample times must increase");
    sol.advance(T(tau - at));
    at = tau;
    out(i, sol.state().x);
  }
}

// The decay test of element e with parameters p (in specs() order): mass m released at rest from
// x0 with the branches pulled out at time t_rel; out(i, x) at each time t_i (s; before t_rel held
// at x0). t_rel is a scalar of the model, so that its derivative flows too. Throws NumericalError
// for parameters the solver cannot take, Error for an element whose solution is not written
// (none now).
template <class T, class Out>
void sample_decay(const Element& e, const T* p, const T& m, const T& x0, const T& t_rel, std::span<const double> t, Out&& out) {
  const double t_end = t.empty() ? 1e-9 : std::max(*std::max_element(t.begin(), t.end()) - value_of(t_rel), 1e-9);
  auto each = [&](auto&& eval) {
    size_t hint = 0;
    for (size_t i = 0; i < t.size(); ++i) out(i, eval(T(T(t[i]) - t_rel), hint));
  };
  switch (e.kind) {
    case ElementKind::coulomb:
    case ElementKind::two_level: {
      // two-level: the breakaway ratio beta = T0s / T0k on both sides, the kinetic limit as T0.
      const bool two = e.kind == ElementKind::two_level;
      const LinkParams<T> L{p[0], p[1], two ? p[3] : p[2], two ? p[4] : p[3]};
      const T beta = two ? T(p[2] / p[3]) : T(1.0);
      const RigDecaySolution<T> sol(pulled_out_setup(m, L, x0, beta, beta), t_end);
      each([&](const T& tau, size_t& hint) {
        T x, v, f;
        sol.eval(tau, x, v, f, &hint);
        return x;
      });
      return;
    }
    case ElementKind::sliders: {
      IwanParams<T> ip{p[0], {}, p[1 + 2 * e.branches]};
      for (int b = 0; b < e.branches; ++b) ip.branches.push_back({p[1 + 2 * b], p[2 + 2 * b]});
      const IwanDecaySolution<T> sol(m, ip, x0, t_end);
      each([&](const T& tau, size_t& hint) {
        T x, v;
        sol.eval(tau, x, v, &hint);
        return x;
      });
      return;
    }
    case ElementKind::iwan: {
      DistributedDecay<T> sol(m, {p[0], p[1], p[2], p[4], p[3]}, x0);
      return sample_integrated(sol, "iwan", x0, t_rel, t, out);
    }
    case ElementKind::progressive: {
      ProgressiveDecay<T> sol(m, {p[0], p[1], p[2], p[3], p[4]}, x0);
      return sample_integrated(sol, "progressive", x0, t_rel, t, out);
    }
    case ElementKind::clearance: {
      ClearanceDecay<T> sol(m, {p[0], p[1], p[2], p[3], p[4]}, x0);
      return sample_integrated(sol, "clearance", x0, t_rel, t, out);
    }
  }
}

// iwan's forced test: Masing's memory along the prescribed path, which starts on the virgin curve
// at the force phi T0 (the record starts mid-cycle; phi = 0 is the relaxed state, as the stop
// operators' branches at phi of their limits).
template <class T, class Out>
void sample_forced_iwan(const T* p, std::span<const double> x, std::span<const double> v, const T& phi, Out&& out) {
  const MasingShape<T> g{p[1], p[2], p[4]};
  if (x.empty()) return;
  const T phic = clamp_scalar(phi, T(-1.0), T(1.0));
  const T a = phic < T(0.0) ? T(-phic) : phic;
  const T u = g.virgin_inverse(T(a * p[2])), from = value_of(phic) < 0 ? T(T(x[0]) + u) : T(T(x[0]) - u);  // m, the virgin origin
  MasingState<T> mem(from);
  mem.move(from, T(x[0]), g);
  for (size_t n = 0; n < x.size(); ++n) {
    if (n) mem.move(T(x[n - 1]), T(x[n]), g);
    const T f = mem.force(T(x[n]), g);
    out(n, T(p[0] * x[n] + f + p[3] * v[n]), f);
  }
}

// clearance's forced test: the play operator along the prescribed path (clearance.hpp), the branch
// starting at the fraction phi of T0 and the play where that force puts it.
template <class T, class Out>
void sample_forced_clearance(const T* p, std::span<const double> x, std::span<const double> v, const T& phi, Out&& out) {
  if (x.empty()) return;
  const PlayLink<T> link({p[0], p[1], p[2], p[3], p[4]});
  PlayState<T> s = link.start(T(x[0]), phi);
  for (size_t n = 0; n < x.size(); ++n) {
    if (n) s = link.moved(s, T(x[n]));
    out(n, T(link.force(s) + p[3] * v[n]), s.f);
  }
}

// The forced test of element e with parameters p: the displacement x (m) and velocity v (m/s)
// prescribed at each sample, every branch starting at the fraction phi of its limit (the record
// starts mid-cycle), the branch forces carried by their stop operators between samples, exact
// for a path linear between the samples:
//   sliders: f_i <- clamp(f_i + k1_i dx, -T0_i, T0_i);
//   two-level: a stuck branch f <- f + k1 dx breaks away beyond T0s and slides at T0k until
//              the displacement reverses; progressive: the main spring k x (1 + (x / x_p)^2).
// out(n, F, f): the link force F = spring + sum f + c v (N) and the branches' sum f (N).
template <class T, class Out>
void sample_forced(const Element& e, const T* p, std::span<const double> x, std::span<const double> v, const T& phi, Out&& out) {
  if (e.kind == ElementKind::iwan) return sample_forced_iwan(p, x, v, phi, out);
  if (e.kind == ElementKind::clearance) return sample_forced_clearance(p, x, v, phi, out);
  const T k = p[0];
  const T c = e.kind == ElementKind::sliders ? p[1 + 2 * e.branches] : p[e.kind == ElementKind::two_level ? 4 : 3];
  std::vector<T> k1, T0;  // per branch; two-level: the kinetic limit as T0
  if (e.kind == ElementKind::sliders)
    for (int b = 0; b < e.branches; ++b) k1.push_back(p[1 + 2 * b]), T0.push_back(p[2 + 2 * b]);
  else k1.push_back(p[1]), T0.push_back(e.kind == ElementKind::two_level ? p[3] : p[2]);
  const T T0s = e.kind == ElementKind::two_level ? p[2] : T0[0];
  std::vector<T> f(k1.size());
  std::vector<int> sliding(k1.size(), 0);  // two-level: +1 / -1 while sliding at the kinetic limit
  for (size_t b = 0; b < f.size(); ++b) f[b] = clamp_scalar(T(phi * T0[b]), T(-T0[b]), T0[b]);
  for (size_t n = 0; n < x.size(); ++n) {
    const double dx = n ? x[n] - x[n - 1] : 0.0;
    T sum(0.0);
    for (size_t b = 0; b < f.size(); ++b) {
      if (e.kind != ElementKind::two_level) {
        f[b] = clamp_scalar(T(f[b] + k1[b] * dx), T(-T0[b]), T0[b]);
      } else if (sliding[b] != 0 && dx * sliding[b] >= 0) {
        // still sliding in its direction: f stays at the kinetic limit
      } else {
        sliding[b] = 0;
        f[b] = f[b] + k1[b] * dx;
        if (value_of(f[b]) > value_of(T0s)) f[b] = T0[b], sliding[b] = 1;
        else if (value_of(f[b]) < -value_of(T0s)) f[b] = -T0[b], sliding[b] = -1;
      }
      sum += f[b];
    }
    T spring = k * x[n];
    if (e.kind == ElementKind::progressive) {
      const T u = T(x[n]) / p[4];
      spring = spring * (T(1.0) + u * u);
    }
    out(n, T(spring + sum + c * v[n]), sum);
  }
}

// The decay's state for loops and figures, as sample_decay's (double): x (m), v (m/s), the
// branches' force sum f (N; the link force is k x + f + c v) and the phase (stick while every
// branch sticks, else the sign of the slipping branches' force).
struct ElementState {
  double x, v, f;
  Phase phase;
  double spring = 0;  // N, the main spring's force (k x but for progressive)
};
template <class Out>
void decay_states(const Element& e, std::span<const double> p, double m, double x0, double t_rel, std::span<const double> t, Out&& out) {
  const double t_end = t.empty() ? 1e-9 : std::max(*std::max_element(t.begin(), t.end()) - t_rel, 1e-9);
  size_t hint = 0;
  if (e.kind == ElementKind::sliders) {
    IwanParams<double> ip{p[0], {}, p[1 + 2 * e.branches]};
    for (int b = 0; b < e.branches; ++b) ip.branches.push_back({p[1 + 2 * b], p[2 + 2 * b]});
    const IwanDecaySolution<double> sol(m, ip, x0, t_end);
    for (size_t i = 0; i < t.size(); ++i) {
      ElementState s{0, 0, 0, Phase::stick};
      sol.eval(t[i] - t_rel, s.x, s.v, &hint);
      const size_t piece = t[i] < t_rel ? 0 : hint;
      for (int b = 0; b < e.branches; ++b) {
        s.f += sol.branch_force(piece, static_cast<size_t>(b), s.x);
        if (const int mode = sol.pieces()[piece].mode[static_cast<size_t>(b)]; mode != 0) s.phase = mode > 0 ? Phase::slip_pos : Phase::slip_neg;
      }
      s.spring = p[0] * s.x;
      out(i, s);
    }
    return;
  }
  // The integrated elements: the solution advanced from sample to sample, its state read by `state`.
  auto integrated = [&](auto& sol, auto&& state) {
    double at = 0;
    for (size_t i = 0; i < t.size(); ++i) {
      const double tau = t[i] - t_rel;
      if (tau > at) sol.advance(tau - at), at = tau;
      out(i, state(tau));
    }
  };
  if (e.kind == ElementKind::iwan) {
    DistributedDecay<double> sol(m, {p[0], p[1], p[2], p[4], p[3]}, x0);
    integrated(sol, [&](double tau) {
      const auto& S = sol.state();
      const bool stuck = tau <= 0 || sol.stuck();
      return ElementState{S.x, tau > 0 ? S.v : 0.0, sol.branch(), stuck ? Phase::stick : (sol.direction() > 0 ? Phase::slip_pos : Phase::slip_neg),
                          p[0] * S.x};
    });
    return;
  }
  if (e.kind == ElementKind::clearance) {
    ClearanceDecay<double> sol(m, {p[0], p[1], p[2], p[3], p[4]}, x0);
    integrated(sol, [&](double tau) {
      const auto& S = sol.state();
      const Phase slip = sol.direction() > 0 ? Phase::slip_pos : Phase::slip_neg;
      return ElementState{S.x, tau > 0 ? S.v : 0.0, sol.branch(), tau > 0 && sol.slipping() ? slip : Phase::stick, p[0] * sol.link_displacement()};
    });
    return;
  }
  if (e.kind == ElementKind::progressive) {
    ProgressiveDecay<double> sol(m, {p[0], p[1], p[2], p[3], p[4]}, x0);
    integrated(sol, [&](double tau) {
      const auto& S = sol.state();
      return ElementState{S.x, tau > 0 ? S.v : 0.0, sol.branch(S), S.mode == 0 ? Phase::stick : (S.mode > 0 ? Phase::slip_pos : Phase::slip_neg),
                          sol.spring(S.x)};
    });
    return;
  }
  const bool two = e.kind == ElementKind::two_level;
  const LinkParams<double> L{p[0], p[1], two ? p[3] : p[2], two ? p[4] : p[3]};
  const double beta = two ? p[2] / p[3] : 1.0;
  const RigDecaySolution<double> sol(pulled_out_setup(m, L, x0, beta, beta), t_end);
  for (size_t i = 0; i < t.size(); ++i) {
    ElementState s{};
    s.phase = sol.eval(t[i] - t_rel, s.x, s.v, s.f, &hint);
    s.spring = p[0] * s.x;
    out(i, s);
  }
}

}  // namespace uicfit
