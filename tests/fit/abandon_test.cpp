// The abandoning of dominated starts (fit/problem.hpp, AbandonDominated), on iteration summaries
// written by hand: the rule is kDominatedFactor times the reference, judged from kDominatedAfter
// iterations on, on the cost where the last accepted step left the start (a rejected step
// reports its trial's cost, which says nothing of where the start stands).
#include <gtest/gtest.h>

#include <future>
#include <limits>

#include "fit/problem.hpp"

namespace uicfit::fit {
namespace {

std::shared_future<double> ready(double v) {
  std::promise<double> p;
  p.set_value(v);
  return p.get_future().share();
}

ceres::IterationSummary step(int iteration, double cost, bool accepted) {
  ceres::IterationSummary s;
  s.iteration = iteration;
  s.cost = cost;
  s.step_is_successful = accepted;
  return s;
}

TEST(AbandonDominated, NotBeforeItsIterationCount) {
  AbandonDominated cb(ready(1.0));
  for (int i = 0; i < kDominatedAfter; ++i) EXPECT_EQ(cb(step(i, 1e6, true)), ceres::SOLVER_CONTINUE) << i;
  EXPECT_EQ(cb(step(kDominatedAfter, 1e6, true)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
}

TEST(AbandonDominated, AtTheFactorOnTheAcceptedCost) {
  AbandonDominated below(ready(100.0));
  EXPECT_EQ(below(step(kDominatedAfter, kDominatedFactor * 100.0 * (1 - 1e-9), true)), ceres::SOLVER_CONTINUE);
  AbandonDominated above(ready(100.0));
  EXPECT_EQ(above(step(kDominatedAfter, kDominatedFactor * 100.0 * (1 + 1e-9), true)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
}

// A start near the optimum whose trial step fails (an infinite trial cost: the residual refused
// the point) is not abandoned; one that has stayed far above is, whatever its trials cost.
TEST(AbandonDominated, ARejectedTrialDoesNotMoveTheStart) {
  AbandonDominated near(ready(100.0));
  EXPECT_EQ(near(step(0, 5000.0, true)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(near(step(1, 101.0, true)), ceres::SOLVER_CONTINUE);
  for (int i = 2; i <= kDominatedAfter + 3; ++i)
    EXPECT_EQ(near(step(i, std::numeric_limits<double>::max(), false)), ceres::SOLVER_CONTINUE) << i;
  AbandonDominated far(ready(100.0));
  EXPECT_EQ(far(step(0, 5e4, true)), ceres::SOLVER_CONTINUE);
  for (int i = 1; i < kDominatedAfter; ++i) EXPECT_EQ(far(step(i, 50.0, false)), ceres::SOLVER_CONTINUE) << i;
  EXPECT_EQ(far(step(kDominatedAfter, 50.0, false)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
}

TEST(AbandonDominated, AnInfiniteReferenceNeverAbandons) {
  AbandonDominated cb(ready(std::numeric_limits<double>::infinity()));
  for (int i = 0; i < 3 * kDominatedAfter; ++i) EXPECT_EQ(cb(step(i, 1e300, true)), ceres::SOLVER_CONTINUE);
}

}  // namespace
}  // namespace uicfit::fit
