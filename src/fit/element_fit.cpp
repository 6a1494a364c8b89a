#include "fit/element_fit.hpp"

#include <algorithm>

#include <ceres/ceres.h>
#include <cmath>
#include <cstdio>
#include <future>
#include <optional>

#include "common/error.hpp"
#include "common/parallel.hpp"

namespace uicfit::fit {

namespace {

// Two-level is optimised in (k, k1, T0s / T0k - 1, T0k, c): the peak's bound T0s >= T0k becomes a
// lower bound of 0, which the trust region keeps, instead of a rejected step. Progressive in
// 1 / x_p, whose 0 is the linear spring (coulomb). Every other element in its own parameters.
template <class T>
void from_optimised(const Element& e, std::vector<T>& p) {
  if (e.kind == ElementKind::two_level) p[2] = p[3] * (T(1.0) + p[2]);
  if (e.kind == ElementKind::progressive) p[4] = T(1.0) / p[4];
}
void to_optimised(const Element& e, std::vector<double>& p) {
  if (e.kind == ElementKind::two_level) p[2] = p[2] / p[3] - 1;
  if (e.kind == ElementKind::progressive) p[4] = 1 / p[4];
}

// The residual of any element on one record, as DecayResidual's and ForcedResidual's for coulomb:
//   decay:  r_i = (offset + drift tau_i + x_e(tau_i; p, x0) - x_i) w_i / sigma,   tau_i = t_i - t_release;
//   forced: r_n = (F_e(x_n, v_n; p, phi) + F_offset - F_n) w_n / sigma.
struct ElementResidual {
  Element element;
  const Block* block;
  std::vector<double> scale;  // the element's physical scales (SI)
  bool optimised = true;      // the block in the optimised coordinates (two-level: T0s / T0k - 1)

  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    const T* phys = blocks[0];
    const T* nuis = blocks[1];
    const size_t n = scale.size();
    std::vector<T> p(n);
    std::vector<double> pv(n);
    for (size_t i = 0; i < n; ++i) p[i] = phys[i] * scale[i];
    if (optimised) from_optimised(element, p);
    for (size_t i = 0; i < n; ++i) pv[i] = value_of(p[i]);
    try {
      element.check(pv);  // bounds and the labels' order: a step that breaks them is rejected
    } catch (const Error&) {
      return false;
    }
    const Block& B = *block;
    auto w = [&](size_t i) { return B.w.empty() ? 1.0 : B.w[i]; };
    if (B.kind == TestKind::forced) {
      const T F_off = nuis[0] * B.nuis_scale[0], phi = nuis[1] * B.nuis_scale[1];
      sample_forced<T>(element, p.data(), B.x, B.v, phi, [&](size_t i, const T& F, const T&) { r[i] = (F + F_off - T(B.F[i])) * w(i) / B.sigma; });
      return true;
    }
    const T x0 = nuis[0] * B.nuis_scale[0], offset = nuis[1] * B.nuis_scale[1];
    const T t_rel = nuis[2] * B.nuis_scale[2], drift = nuis[3] * B.nuis_scale[3];
    try {
      sample_decay<T>(element, p.data(), T(B.mass), x0, t_rel, B.t, [&](size_t i, const T& x) {
        r[i] = (offset + drift * (T(B.t[i]) - t_rel) + x - T(B.x[i])) * w(i) / B.sigma;
      });
    } catch (const NumericalError&) {
      return false;
    }
    return true;
  }
};

// The residual with its blocks' sizes fixed at compile time: one pass of Jets of size N + M
// instead of the dynamic cost function's passes of four (sliders:2: three passes).
template <int N>
struct FixedSizeElementResidual {
  ElementResidual inner;
  template <class T>
  bool operator()(const T* phys, const T* nuis, T* r) const {
    const T* blocks[2] = {phys, nuis};
    return inner(blocks, r);
  }
};

template <int N, int M>
ceres::CostFunction* fixed_cost(ElementResidual res, int residuals) {
  return new ceres::AutoDiffCostFunction<FixedSizeElementResidual<N>, ceres::DYNAMIC, N, M>(new FixedSizeElementResidual<N>{std::move(res)},
                                                                                             residuals);
}
template <int M>
ceres::CostFunction* sized_cost(ElementResidual res, int residuals) {
  switch (res.scale.size()) {
    case 4: return fixed_cost<4, M>(std::move(res), residuals);
    case 5: return fixed_cost<5, M>(std::move(res), residuals);
    case 6: return fixed_cost<6, M>(std::move(res), residuals);
    default: {
      const int n = static_cast<int>(res.scale.size());
      auto* cf = new ceres::DynamicAutoDiffCostFunction<ElementResidual, 4>(new ElementResidual(std::move(res)));
      cf->AddParameterBlock(n);
      cf->AddParameterBlock(M);
      cf->SetNumResiduals(residuals);
      return cf;
    }
  }
}
// A decay's four nuisances, a forced test's two.
ceres::CostFunction* element_cost(ElementResidual res, int residuals) {
  return res.block->kind == TestKind::forced ? sized_cost<2>(std::move(res), residuals) : sized_cost<4>(std::move(res), residuals);
}

// --bound LO:HI on the element's parameters, on theta = p / scale (the element's own coordinates).
void set_user_bounds(ceres::Problem& pb, const Element& e, const FitOptions& opt, double* theta, const std::vector<double>& scale) {
  const auto specs = e.specs();
  for (size_t i = 0; i < specs.size(); ++i)
    if (const auto it = opt.bounds.find(std::string(specs[i].name)); it != opt.bounds.end()) {
      // The start moved inside the bounds first: Ceres starts from a feasible point only.
      if (it->second.lo) theta[i] = std::max(theta[i], *it->second.lo / scale[i]);
      if (it->second.hi) theta[i] = std::min(theta[i], *it->second.hi / scale[i]);
      if (it->second.lo) pb.SetParameterLowerBound(theta, static_cast<int>(i), std::max(0.0, *it->second.lo / scale[i]));
      if (it->second.hi) pb.SetParameterUpperBound(theta, static_cast<int>(i), *it->second.hi / scale[i]);
    }
}

// The element's parameters `held` (indices) constant in pb: the whole block when every one is
// held (verify: the set's physics, the nuisances fitted), else a subset.
void hold_parameters(ceres::Problem& pb, double* theta, size_t n, const std::vector<int>& held) {
  if (held.size() == n) pb.SetParameterBlockConstant(theta);
  else if (!held.empty()) pb.SetManifold(theta, new ceres::SubsetManifold(static_cast<int>(n), held));
}

// Start variant v of element e from the coulomb fit's link (SI) and the first record's release
// (a decay) or largest excursion (a forced test).
std::vector<double> coulomb_start(const Problem& P, const RunOutput& coulomb, const Element& e, int v) {
  const std::array<double, 4> q{coulomb.theta[0] * P.scale[0], coulomb.theta[1] * P.scale[1], coulomb.theta[2] * P.scale[2],
                                coulomb.theta[3] * P.scale[3]};
  const Block& B0 = P.blocks[0];
  double x0 = 0;  // m
  if (B0.kind == TestKind::decay) x0 = coulomb.nuis[0][0] * B0.nuis_scale[0];
  else
    for (double xi : B0.x) x0 = std::max(x0, std::abs(xi));
  return e.start_from_coulomb(q, x0, v);
}

// The iteration limit is no verdict on a start that was still descending: one continuation, as
// the coulomb fit's.
ceres::Solver::Summary solve_continued(const ceres::Solver::Options& so, ceres::Problem& pb) {
  ceres::Solver::Summary sum;
  ceres::Solve(so, &pb, &sum);
  if (sum.termination_type == ceres::NO_CONVERGENCE) {
    const int before = static_cast<int>(sum.iterations.size()) - 1;
    ceres::Solve(so, &pb, &sum);
    if (sum.termination_type == ceres::NO_CONVERGENCE)
      sum.message = "no convergence in " + std::to_string(before) + " + " + std::to_string(sum.iterations.size() - 1) + " iterations";
  }
  return sum;
}

// Element e fitted from start variant v; not converged at an infinite cost when the solution is
// not usable (never chosen).
ElementFit fit_start(const Problem& P, const RunOutput& coulomb, const Element& e, int v, const FitOptions& opt, bool abandon_dominated) {
  long n = 0;
  for (const auto& B : P.blocks) n += static_cast<long>(B.n());
  ElementFit out{e, {}, {e.name(), 0, std::numeric_limits<double>::infinity(), n, false, e.nests_coulomb()}, "no usable solution", {}, {}};
  std::vector<double> p = coulomb_start(P, coulomb, e, v);
  // --start, --fix and --bound by the element's parameter names (fit.cpp checks the names). A
  // constrained fit runs in the element's own coordinates, where the user's values apply as given.
  const auto specs = e.specs();
  std::vector<int> held;
  bool constrained = false;
  for (size_t i = 0; i < p.size(); ++i) {
    const std::string name(specs[i].name);
    if (opt.start.count(name)) p[i] = opt.start.at(name);
    if (opt.fix.count(name)) p[i] = opt.fix.at(name), held.push_back(static_cast<int>(i));
    constrained = constrained || opt.fix.count(name) || opt.bounds.count(name);
  }
  if (constrained) {
    out.fixed.assign(p.size(), false);
    for (int i : held) out.fixed[static_cast<size_t>(i)] = true;
    try {
      e.check(p);
    } catch (const Error& err) {
      out.termination = std::string("its start breaks the element's constraints: ") + err.what();
      return out;
    }
  }
  if (!constrained) to_optimised(e, p);
  std::vector<double> scale(p.size());
  for (size_t i = 0; i < p.size(); ++i) scale[i] = std::max(std::abs(p[i]), i + 1 == p.size() ? std::max(P.scale[3], 1.0) : 1e-9);
  if (e.kind == ElementKind::two_level && !constrained) scale[2] = 0.1;
  std::vector<double> theta(p.size());
  for (size_t i = 0; i < p.size(); ++i) theta[i] = p[i] / scale[i];
  std::vector<std::vector<double>> nuis = coulomb.nuis;
  ceres::Problem pb;
  int free = static_cast<int>(p.size());
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& B = P.blocks[b];
    pb.AddResidualBlock(element_cost({e, &B, scale, !constrained}, static_cast<int>(B.n())), nullptr, theta.data(), nuis[b].data());
    configure_nuisances(pb, B, nuis[b].data());
    for (bool fx : B.nuis_fixed) free += fx ? 0 : 1;
  }
  for (size_t i = 0; i < p.size(); ++i) pb.SetParameterLowerBound(theta.data(), static_cast<int>(i), 0.0);
  set_user_bounds(pb, e, opt, theta.data(), scale);
  hold_parameters(pb, theta.data(), p.size(), held);
  free -= static_cast<int>(held.size());
  // A nesting element reaches coulomb's optimum; a start still far above it is a local valley.
  ceres::Solver::Options so = solver_options(opt);
  std::promise<double> ref;
  ref.set_value(coulomb.outcome.cost);
  AbandonDominated dominated(ref.get_future().share());
  if (e.nests_coulomb() && abandon_dominated) so.callbacks.push_back(&dominated);
  const ceres::Solver::Summary sum = solve_continued(so, pb);
  if (!sum.IsSolutionUsable()) return out;
  out.params.resize(p.size());
  for (size_t i = 0; i < p.size(); ++i) out.params[i] = theta[i] * scale[i];
  if (!constrained) from_optimised(e, out.params);
  out.nuis = std::move(nuis);
  out.candidate = {e.name(), free, sum.final_cost, n, sum.termination_type == ceres::CONVERGENCE, e.nests_coulomb() && !constrained};
  out.termination = ceres::TerminationTypeToString(sum.termination_type);
  if (sum.termination_type == ceres::USER_SUCCESS) {
    char b[200];
    std::snprintf(b, sizeof b, "ABANDONED: dominated, cost %.6g after %d iterations above %g x coulomb's optimum %.6g", sum.final_cost,
                  static_cast<int>(sum.iterations.size()) - 1, kDominatedFactor, coulomb.outcome.cost);
    out.termination = b;
  }
  return out;
}

// A converged start beats one that is not; between equals the lower cost wins.
bool better(const ElementFit& a, const ElementFit& b) {
  return a.candidate.converged != b.candidate.converged ? a.candidate.converged : a.candidate.cost < b.candidate.cost;
}

}  // namespace

std::vector<double> add_element_residuals(ceres::Problem& pb, const Problem& P, const ElementFit& f, std::vector<double>& theta,
                                          std::vector<std::vector<double>>& nuis) {
  std::vector<double> scale(f.params.size());
  theta.resize(f.params.size());
  for (size_t i = 0; i < scale.size(); ++i) scale[i] = std::abs(f.params[i]) > 0 ? std::abs(f.params[i]) : 1.0, theta[i] = f.params[i] / scale[i];
  nuis = f.nuis;
  for (size_t b = 0; b < P.blocks.size(); ++b)
    pb.AddResidualBlock(element_cost({f.element, &P.blocks[b], scale, false}, static_cast<int>(P.blocks[b].n())), nullptr, theta.data(),
                        nuis[b].data());
  return scale;
}

ElementFit solve_element_held(const Problem& P, const ElementFit& from, size_t held, double value, const FitOptions& opt) {
  ElementFit out = from;
  std::vector<double>& p = out.params;
  p[held] = value;
  // Two-level's order T0s >= T0k carried along: the partner moves with the held value.
  if (from.element.kind == ElementKind::two_level) {
    if (held == 3) p[2] = std::max(p[2], value);
    if (held == 2) p[3] = std::min(p[3], value);
  }
  out.candidate.cost = std::numeric_limits<double>::infinity();
  out.candidate.converged = false;
  try {
    from.element.check(p);
  } catch (const Error& e) {
    out.termination = e.what();  // beyond the element's labels' order: the profile's side ends
    return out;
  }
  ceres::Problem pb;
  std::vector<double> theta;
  std::vector<std::vector<double>> nuis;
  const std::vector<double> scale = add_element_residuals(pb, P, out, theta, nuis);
  for (size_t b = 0; b < P.blocks.size(); ++b) configure_nuisances(pb, P.blocks[b], nuis[b].data());
  for (size_t i = 0; i < theta.size(); ++i) pb.SetParameterLowerBound(theta.data(), static_cast<int>(i), 0.0);
  set_user_bounds(pb, from.element, opt, theta.data(), scale);
  std::vector<int> hold{static_cast<int>(held)};
  for (size_t i = 0; i < from.fixed.size(); ++i)
    if (from.fixed[i] && i != held) hold.push_back(static_cast<int>(i));
  hold_parameters(pb, theta.data(), theta.size(), hold);
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(opt), &pb, &sum);
  out.termination = ceres::TerminationTypeToString(sum.termination_type);
  if (!sum.IsSolutionUsable()) return out;
  for (size_t i = 0; i < p.size(); ++i) p[i] = theta[i] * scale[i];
  p[held] = value;
  out.nuis = std::move(nuis);
  out.candidate.cost = sum.final_cost;
  out.candidate.converged = sum.termination_type == ceres::CONVERGENCE;
  return out;
}

std::vector<Element> default_candidates() {
  return {Element::parse("coulomb"), Element::parse("sliders:2"), Element::parse("two-level"), Element::parse("progressive"),
          Element::parse("iwan")};
}

std::vector<ElementFit> refit_elements(const Problem& P, const RunOutput& coulomb, const std::vector<Element>& elements,
                                       const FitOptions& opt, bool abandon_dominated) {
  // Every (element, start) pair on the fit's workers; then each element's best start, in order.
  // The integrated and the many-branch elements first: the longest jobs claimed first balance the workers.
  std::vector<std::pair<size_t, int>> jobs;
  for (size_t e = 0; e < elements.size(); ++e)
    for (int v = 0; v < elements[e].start_count(); ++v) jobs.push_back({e, v});
  auto weight = [&](const std::pair<size_t, int>& j) {
    const Element& el = elements[j.first];
    return el.kind == ElementKind::progressive || el.kind == ElementKind::iwan || el.kind == ElementKind::clearance ? 100 : el.kind == ElementKind::sliders ? 10 * el.branches : 1;
  };
  std::stable_sort(jobs.begin(), jobs.end(), [&](const auto& a, const auto& b) { return weight(a) > weight(b); });
  std::vector<ElementFit> runs(jobs.size());
  parallel_for(jobs.size(), opt.threads,
               [&](size_t j) { runs[j] = fit_start(P, coulomb, elements[jobs[j].first], jobs[j].second, opt, abandon_dominated); });
  std::vector<ElementFit> out;
  for (size_t e = 0; e < elements.size(); ++e) {
    std::optional<ElementFit> best;
    for (size_t j = 0; j < jobs.size(); ++j)
      if (jobs[j].first == e && (!best || better(runs[j], *best))) best = runs[j];
    out.push_back(std::move(*best));
  }
  return out;
}

}  // namespace uicfit::fit
