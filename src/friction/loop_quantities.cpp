#include "friction/loop_quantities.hpp"

#include <ceres/jet.h>

#include "common/error.hpp"

namespace uicfit {

namespace {
// Jets of the element's own size (coulomb 4, up to sliders:4's 10): a fit pays for its parameters only.
template <int N>
std::vector<LoopQuantityRow> rows_by_jets(const Element& e, std::span<const double> p, std::span<const double> amplitudes) {
  using Jet = ceres::Jet<double, N>;
  const size_t n = p.size();
  std::vector<Jet> pj(n);
  for (size_t i = 0; i < n; ++i) pj[i] = Jet(p[i], static_cast<int>(i));
  std::vector<LoopQuantityRow> rows;
  for (double A : amplitudes) {
    const LoopQuantities<Jet> q = loop_quantities<Jet>(e, pj.data(), A);
    rows.push_back({"energy per cycle", "J", A, q.energy.a, q.energy.v.head(static_cast<long>(n))});
    rows.push_back({"secant stiffness", "N/m", A, q.secant.a, q.secant.v.head(static_cast<long>(n))});
  }
  return rows;
}
}  // namespace

std::vector<LoopQuantityRow> loop_quantity_rows(const Element& e, std::span<const double> p, std::span<const double> amplitudes) {
  if (p.size() <= 4) return rows_by_jets<4>(e, p, amplitudes);
  if (p.size() <= 6) return rows_by_jets<6>(e, p, amplitudes);
  if (p.size() <= 10) return rows_by_jets<10>(e, p, amplitudes);
  throw Error("loop quantities: the element " + e.name() + " has more parameters than their derivatives carry");
}

LoopQuantityRow breakout_force_row(const Element& e, std::span<const double> p) {
  LoopQuantityRow r{"breakout force", "N", 0.0, 0.0, Eigen::VectorXd::Zero(static_cast<long>(p.size()))};
  std::vector<size_t> limits{2};  // coulomb, progressive: T0; two-level: T0s
  if (e.kind == ElementKind::sliders)
    for (int b = 1; b < e.branches; ++b) limits.push_back(static_cast<size_t>(2 + 2 * b));
  for (size_t i : limits) r.value += p[i], r.gradient[static_cast<long>(i)] = 1.0;
  return r;
}

}  // namespace uicfit
