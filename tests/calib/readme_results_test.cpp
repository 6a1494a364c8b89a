// The README's result tables recomputed: the bundled fits, the rigid geometry's equivalent
// conicity and the linear critical speeds of the four sets, each compared within the rounding it
// is printed with (half a unit of its last non-zero digit), so that the README cannot drift from
// the code. The critical-speed brackets and verify ratios are the main job's (too slow here).
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "contact/geometry.hpp"
#include "fit/fit.hpp"
#include "test_util.hpp"
#include "wagon/eigen.hpp"
#include "wagon/running.hpp"

namespace uicfit {
namespace {

std::vector<std::string> readme_lines() {
  std::istringstream in(test::slurp(test::source_dir() / "README.md"));
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::vector<std::string> cells(const std::string& row) {
  std::vector<std::string> c;
  std::string cell;
  for (std::istringstream s(row.substr(1)); std::getline(s, cell, '|');) {
    const auto a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
    c.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
  }
  return c;
}

// Half a unit of the last non-zero digit of a printed number ("2.08e5" -> 500, "2050" -> 5,
// "0.303" -> 0.0005, "98.1" -> 0.05).
double rounding(const std::string& printed) {
  std::string mant = printed;
  int exp10 = 0;
  if (const auto e = printed.find_first_of("eE"); e != std::string::npos) {
    mant = printed.substr(0, e);
    exp10 = std::stoi(printed.substr(e + 1));
  }
  const auto dot = mant.find('.');
  const std::string digits = dot == std::string::npos ? mant : mant.substr(0, dot) + mant.substr(dot + 1);
  const int int_digits = static_cast<int>(dot == std::string::npos ? mant.size() : dot);
  const auto last = digits.find_last_not_of('0');
  const int pos = int_digits - 1 - static_cast<int>(last);  // power of ten of the last non-zero digit
  return 0.5 * std::pow(10.0, pos + exp10);
}

void expect_printed(const std::string& printed, double value, const std::string& what) {
  EXPECT_NEAR(value, std::stod(printed), rounding(printed) * (1 + 1e-9)) << what << ": README says " << printed;
}

fit::FitResult fit_bundled(const std::string& name) {
  return fit::fit_tests({read_measurement(test::source_dir() / "measurements" / (name + ".csv"))}, {});
}

TEST(ReadmeResults, RoundingOfAPrintedNumber) {
  EXPECT_DOUBLE_EQ(rounding("2.08e5"), 500);
  EXPECT_DOUBLE_EQ(rounding("2050"), 5);
  EXPECT_DOUBLE_EQ(rounding("1934"), 0.5);
  EXPECT_DOUBLE_EQ(rounding("0.303"), 0.0005);
  EXPECT_NEAR(rounding("98.1"), 0.05, 1e-15);
}

// "| test | k | k1 | T0 | c | note |": every row's tests (names joined by "/"), every value.
TEST(ReadmeResults, BundledFitTable) {
  const auto lines = readme_lines();
  size_t i = 0;
  while (i < lines.size() && lines[i].rfind("| test | k [N/m]", 0) != 0) ++i;
  ASSERT_LT(i, lines.size()) << "the bundled-fit table is missing from the README";
  int rows = 0;
  for (i += 2; i < lines.size() && lines[i].rfind("|", 0) == 0; ++i, ++rows) {
    const auto c = cells(lines[i]);
    ASSERT_GE(c.size(), 5u) << lines[i];
    // "lat-empty-decay-01/02/03", "lat-loaded-decay-01 / forced-01": expand the short forms (a
    // bare number replaces the last field, "kind-NN" the last two).
    std::vector<std::string> names;
    std::string part;
    for (std::istringstream s(c[0]); std::getline(s, part, '/');) {
      part = part.substr(part.find_first_not_of(' '), part.find_last_not_of(' ') - part.find_first_not_of(' ') + 1);
      if (names.empty()) names.push_back(part);
      else if (part.find('-') == std::string::npos) names.push_back(names[0].substr(0, names[0].rfind('-') + 1) + part);
      else names.push_back(names[0].substr(0, names[0].find('-', names[0].find('-') + 1) + 1) + part);
    }
    for (size_t t = 0; t < names.size(); ++t) {
      const fit::FitResult r = fit_bundled(names[t]);
      for (size_t p = 0; p < 4; ++p) {
        std::string cell = c[1 + p];
        // "2100 / 1840": one value per test of the row.
        if (cell.find(" / ") != std::string::npos) {
          std::vector<std::string> parts;
          for (size_t a = 0, b; a != std::string::npos; a = b == std::string::npos ? b : b + 3)
            b = cell.find(" / ", a), parts.push_back(cell.substr(a, b == std::string::npos ? b : b - a));
          cell = parts.at(t);
        }
        const auto& e = r.params[p];
        const std::string what = names[t] + " " + e.name;
        if (cell.rfind("n.i.", 0) == 0) {
          EXPECT_FALSE(e.identifiable) << what;
        } else if (cell.rfind(">= ", 0) == 0) {
          ASSERT_TRUE(e.lower_bound.has_value()) << what;
          expect_printed(cell.substr(3, cell.find(' ', 3) - 3), *e.lower_bound, what + " lower bound");
        } else {
          expect_printed(cell, e.value, what);
        }
      }
    }
  }
  EXPECT_GE(rows, 6);
}

// "equivalent conicity at 1 to 6 mm is unchanged, 0.360, 0.224, ...": the rigid geometry's.
TEST(ReadmeResults, EquivalentConicity) {
  std::string text;
  for (const auto& l : readme_lines()) text += l + " ";
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(conicity at 1 to 6 mm is unchanged, ([0-9., ]+) \()")));
  std::vector<std::string> values;
  std::string v;
  for (std::istringstream s(m[1].str()); std::getline(s, v, ',');) values.push_back(v.substr(v.find_first_not_of(' ')));
  ASSERT_EQ(values.size(), 6u);
  const contact::ContactGeometry g(std::make_shared<contact::S1002Wheel>(), std::make_shared<contact::Uic60Rail>(), contact::TrackSettings{});
  for (int a = 1; a <= 6; ++a) expect_printed(values[static_cast<size_t>(a - 1)], g.equivalent_conicity(a * 1e-3), std::to_string(a) + " mm");
}

// "| set | linear critical speed, links stuck | ...": eigen with its defaults (20 to 200 km/h).
TEST(ReadmeResults, LinearCriticalSpeeds) {
  const auto lines = readme_lines();
  size_t i = 0;
  while (i < lines.size() && lines[i].rfind("| set | linear critical speed", 0) != 0) ++i;
  ASSERT_LT(i, lines.size());
  int rows = 0;
  for (i += 2; i < lines.size() && lines[i].rfind("|", 0) == 0; ++i, ++rows) {
    const auto c = cells(lines[i]);
    std::string set = c[0];
    for (auto& ch : set) ch = static_cast<char>(std::tolower(ch));
    const auto P = wagon::Parameters::read(test::source_dir() / "params" / ("hbbills311-" + set + ".toml"));
    const wagon::FreightWagon w(P);
    const auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
    const auto R = wagon::eigen_study(w, rs, {});
    ASSERT_TRUE(R.critical_kmh.has_value()) << set;
    expect_printed(c[1].substr(0, c[1].find(' ')), *R.critical_kmh, set);
  }
  EXPECT_EQ(rows, 4);
}

}  // namespace
}  // namespace uicfit
