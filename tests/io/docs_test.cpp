// The data page's plausibility table is the declarations' (common/plausibility.hpp), row by row:
// the page cannot drift from what inspect, the sidecar writer and the fit check.
#include <gtest/gtest.h>

#include "common/plausibility.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

TEST(Docs, TheDataPagesPlausibilityTableIsTheDeclarations) {
  const std::string page = test::slurp(test::source_dir() / "docs/data.md");
  ASSERT_FALSE(page.empty());
  for (const auto& r : plausible::kRanges) {
    const std::string row = "| " + std::string(r.name) + " | " + plausible::span_text(r) + " | " + std::string(r.doc) + " |";
    EXPECT_NE(page.find(row), std::string::npos) << "docs/data.md lacks the row\n" << row;
  }
}

}  // namespace
}  // namespace uicfit
