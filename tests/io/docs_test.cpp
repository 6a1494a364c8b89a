// The data page's plausibility table is the declarations' (common/plausibility.hpp), row by row:
// the page cannot drift from what inspect, the sidecar writer and the fit check.
#include <gtest/gtest.h>

#include <cstdio>

#include "common/plausibility.hpp"
#include "io/units.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

TEST(Docs, TheDataPagesPlausibilityTableIsTheDeclarations) {
  const std::string page = test::slurp(test::source_dir() / "docs/data.md");
  ASSERT_FALSE(page.empty());
  for (const auto& r : plausible::kRanges) {
    // Which test kinds a row judges (issue 45: a forced test's model has no mass).
    const std::string kinds = plausible::applies_to_decay(r.name) && plausible::applies_to_forced(r.name) ? "decay, forced"
                              : plausible::applies_to_decay(r.name)                                        ? "decay"
                                                                                                           : "forced";
    const std::string row = "| " + std::string(r.name) + " | " + plausible::span_text(r) + " | " + kinds + " | " + std::string(r.doc) + " |";
    EXPECT_NE(page.find(row), std::string::npos) << "docs/data.md lacks the row\n" << row;
  }
}

// The units table (issue 46) is the declarations' (io/units.hpp): every unit with its factor to SI,
// its spellings and whether a file without units is read in it by guess.
TEST(Docs, TheDataPagesUnitTableIsTheDeclarations) {
  const std::string page = test::slurp(test::source_dir() / "docs/data.md");
  for (auto q : io::kChannels)
    for (const auto& u : io::units_of(q)) {
      char factor[32];
      std::snprintf(factor, sizeof factor, "%.14g", u.to_si);
      std::string aliases;
      for (auto a : u.aliases) aliases += (aliases.empty() ? "`" : ", `") + std::string(a) + "`";
      const std::string row = "| " + std::string(io::to_string(q)) + " | `" + std::string(u.name) + "` | " + factor + " " + io::si_unit(q) + " | " +
                              std::string(u.doc) + " | " + aliases + " | " + (u.guessed ? "yes" : "no") + " |";
      EXPECT_NE(page.find(row), std::string::npos) << "docs/data.md lacks the row\n" << row;
    }
}

}  // namespace
}  // namespace uicfit
