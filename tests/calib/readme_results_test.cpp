// The result tables of the manual (README.md and docs/*.md) recomputed: the bundled fits, the rigid geometry's equivalent
// conicity and the linear critical speeds of the four sets, each compared within the rounding it
// is printed with (half a unit of its last non-zero digit), so that the manual cannot drift from
// the code; the critical-speed table of the four base sets with the default settings, and the
// main job's chain (bundled fits -> regenerated sets -> verify on the wagon, at rest and at speed)
// with the verify ratios and track shift forces the manual quotes.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "calib/regen.hpp"
#include "calib/verify.hpp"
#include "calib/verify_running.hpp"
#include "contact/geometry.hpp"
#include "contact/table.hpp"
#include "fit/result_json.hpp"
#include "io/param_file.hpp"
#include "fit/fit.hpp"
#include "base_sets.hpp"
#include "study/study.hpp"
#include "test_util.hpp"
#include "wagon/eigen.hpp"
#include "wagon/running.hpp"

namespace uicfit {
namespace {

std::vector<std::string> readme_lines() {
  std::istringstream in(test::manual_text());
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

// Half a unit of the last printed digit, trailing zeros of a whole number not counted ("2.08e5"
// -> 500, "2050" -> 5, "0.303" -> 0.0005, "98.1" -> 0.05, "8.0" -> 0.05).
double rounding(const std::string& printed) {
  std::string mant = printed;
  int exp10 = 0;
  if (const auto e = printed.find_first_of("eE"); e != std::string::npos) {
    mant = printed.substr(0, e);
    exp10 = std::stoi(printed.substr(e + 1));
  }
  const auto dot = mant.find('.');
  if (dot != std::string::npos) return 0.5 * std::pow(10.0, exp10 - static_cast<int>(mant.size() - dot - 1));
  const auto last = mant.find_last_not_of('0');
  const int zeros = last == std::string::npos ? 0 : static_cast<int>(mant.size() - 1 - last);
  return 0.5 * std::pow(10.0, zeros + exp10);
}

void expect_printed(const std::string& printed, double value, const std::string& what) {
  EXPECT_NEAR(value, std::stod(printed), rounding(printed) * (1 + 1e-9)) << what << ": the manual says " << printed;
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
  EXPECT_NEAR(rounding("0.0"), 0.05, 1e-15);
  EXPECT_NEAR(rounding("8.0"), 0.05, 1e-15);
}

std::string readme_text() { return test::manual_one_line(); }

// The numbers a pattern captures in the manual (README and docs/) (one match required).
std::vector<std::string> captured(const std::string& pattern) {
  std::smatch m;
  const std::string text = readme_text();
  if (!std::regex_search(text, m, std::regex(pattern))) {
    ADD_FAILURE() << "the manual no longer says: " << pattern;
    return {};
  }
  std::vector<std::string> out;
  for (size_t i = 1; i < m.size(); ++i) out.push_back(m[i].str());
  return out;
}

// "| test | k | k1 | T0 | c | note |": every row's tests (names joined by "/"), every value.
TEST(ReadmeResults, BundledFitTable) {
  const auto lines = readme_lines();
  size_t i = 0;
  while (i < lines.size() && lines[i].rfind("| test | k [N/m]", 0) != 0) ++i;
  ASSERT_LT(i, lines.size()) << "the bundled-fit table is missing from the manual";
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
  const std::string text = readme_text();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(conicity at 1 to 6 mm is unchanged, ([0-9., ]+) \()")));
  std::vector<std::string> values;
  std::string v;
  for (std::istringstream s(m[1].str()); std::getline(s, v, ',');) values.push_back(v.substr(v.find_first_not_of(' ')));
  ASSERT_EQ(values.size(), 6u);
  const contact::ContactGeometry g(std::make_shared<contact::S1002Wheel>(), std::make_shared<contact::Uic60Rail>(), contact::TrackSettings{});
  for (int a = 1; a <= 6; ++a) expect_printed(values[static_cast<size_t>(a - 1)], g.equivalent_conicity(a * 1e-3), std::to_string(a) + " mm");
}

// A table cell without its "(was ...)" history.
std::string current(std::string cell) {
  for (auto a = cell.find(" (was"); a != std::string::npos; a = cell.find(" (was")) cell.erase(a, cell.find(')', a) - a + 1);
  return cell;
}

// "| set | linear critical speed, links stuck | ...": eigen with its defaults (20 to 200 km/h),
// and the frequency of the mode that crosses.
TEST(ReadmeResults, LinearCriticalSpeeds) {
  const auto lines = readme_lines();
  size_t i = 0;
  while (i < lines.size() && lines[i].rfind("| set | linear critical speed", 0) != 0) ++i;
  ASSERT_LT(i, lines.size());
  int rows = 0, slipping_rows = 0;
  for (i += 2; i < lines.size() && lines[i].rfind("|", 0) == 0; ++i, ++rows) {
    const auto c = cells(lines[i]);
    std::string set = c[0];
    for (auto& ch : set) ch = static_cast<char>(std::tolower(ch));
    const auto P = wagon::Parameters::read(test::source_dir() / "params" / ("hbbills311-" + set + ".toml"));
    const wagon::FreightWagon w(P);
    const auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
    const auto R = wagon::eigen_study(w, rs, {});
    if (c[1].rfind("none up to ", 0) == 0) {  // "none up to 200 km/h": every mode damped over the study's range
      EXPECT_FALSE(R.critical_kmh.has_value()) << set;
      EXPECT_EQ(R.points.back().speed_kmh, std::stod(c[1].substr(11))) << set;
      continue;
    }
    ASSERT_TRUE(R.critical_kmh.has_value()) << set;
    expect_printed(c[1].substr(0, c[1].find(' ')), *R.critical_kmh, set);
    // The crossing mode's frequency: the number before " Hz" in the mode cell.
    const std::string mode = current(c[2]);
    const size_t hz = mode.rfind(" Hz");
    ASSERT_NE(hz, std::string::npos) << set << ": " << mode;
    const size_t from = mode.find_last_of(' ', hz - 1) + 1;
    ASSERT_TRUE(R.critical_mode.has_value()) << set;
    expect_printed(mode.substr(from, hz - from), R.critical_mode->frequency_hz, set + " crossing mode");
    // "links slipping": "29.4 km/h (body lateral + yaw, 0.91 Hz)", where the manual gives one.
    std::smatch m;
    const std::string slipping = c.size() > 3 ? c[3] : "";
    if (std::regex_search(slipping, m, std::regex(R"(^([0-9.]+) km/h \(.*, ([0-9.]+) Hz\))"))) {
      wagon::EigenSettings es;
      es.links = wagon::LinkLinearisation::slipping;
      const auto S = wagon::eigen_study(w, rs, es);
      ASSERT_TRUE(S.critical_kmh && S.critical_mode) << set << ", links slipping";
      expect_printed(m[1], *S.critical_kmh, set + " linear critical speed, links slipping");
      expect_printed(m[2], S.critical_mode->frequency_hz, set + " crossing mode, links slipping");
      ++slipping_rows;
    }
  }
  EXPECT_EQ(rows, 4);
  EXPECT_EQ(slipping_rows, 1);  // the empty set's
}

const wagon::BifurcationPoint& step_at(const wagon::CriticalSpeedResult& R, double kmh) {
  for (const auto& b : R.steps)
    if (std::abs(b.speed_kmh - kmh) < 1e-6) return b;
  throw std::runtime_error("no speed step at " + std::to_string(kmh) + " km/h");
}

// "0.89 mm, 1.9 Hz" or "none, 0.0 mm": the branch from above at that speed.
void expect_cycle(const std::string& cell, const wagon::BifurcationPoint& b, const std::string& what) {
  std::smatch m;
  if (std::regex_search(cell, m, std::regex(R"(^\s*none, ([0-9.]+) mm)"))) {
    EXPECT_FALSE(b.hunting_from_above) << what;
    expect_printed(m[1], b.amplitude_from_above_mm, what + " amplitude");
  } else {
    ASSERT_TRUE(std::regex_search(cell, m, std::regex(R"(^\s*([0-9.]+) mm, ([0-9.]+) Hz)"))) << what << ": " << cell;
    EXPECT_TRUE(b.hunting_from_above) << what;
    expect_printed(m[1], b.amplitude_from_above_mm, what + " amplitude");
    expect_printed(m[2], b.frequency_hz, what + " frequency");
  }
}

// The element choice on the bundled worn decay (fit --compare-elements), as README and
// docs/fitting.md print it.
TEST(ReadmeResults, TheWornDecaysElementChoice) {
  fit::FitOptions o;
  o.element = "auto";
  const auto R = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-worn.csv")}, o);
  EXPECT_EQ(R.element_chosen, "progressive");
  ASSERT_EQ(R.element, "progressive");  // the result is the chosen element's
  ASSERT_EQ(R.params.size(), 5u);
  ASSERT_TRUE(R.params[2].std_error && R.params[4].std_error && R.element_delta_bic);
  const auto se = captured(R"(chooses the progressive main spring \(x_p = ([0-9.]+) ± ([0-9.]+) m, T0 = ([0-9.]+) ± ([0-9.]+) N,\s+Newey-West errors: its residuals stay correlated\), if only weakly \(BIC lower by ([0-9.]+)\))");
  EXPECT_EQ(R.interval, "newey-west");
  ASSERT_EQ(se.size(), 5u);
  expect_printed(se[0], R.params[4].value, "worn x_p");
  expect_printed(se[1], *R.params[4].std_error, "worn x_p standard error");
  expect_printed(se[2], R.params[2].value, "worn T0");
  expect_printed(se[3], *R.params[2].std_error, "worn T0 standard error");
  expect_printed(se[4], *R.element_delta_bic, "worn delta BIC");
  auto candidate = [&](const std::string& e) -> const fit::FitResult::ElementCandidate& {
    for (const auto& c : R.element_candidates)
      if (c.element == e) return c;
    throw std::runtime_error("no candidate " + e);
  };
  auto param = [](const fit::FitResult::ElementCandidate& c, const std::string& n) {
    for (const auto& [k, v] : c.params)
      if (k == n) return v;
    throw std::runtime_error("no parameter " + n);
  };
  const auto v = captured(R"(the static peak \(T0s = ([0-9]+) N over T0k = ([0-9]+) N\) lowers the BIC by ([0-9.]+))");
  ASSERT_EQ(v.size(), 3u);
  expect_printed(v[0], param(candidate("two-level"), "T0s"), "worn T0s");
  expect_printed(v[1], param(candidate("two-level"), "T0k"), "worn T0k");
  expect_printed(v[2], candidate("coulomb").bic - candidate("two-level").bic, "worn two-level delta BIC");
  const auto p = captured(R"(likelihood-ratio p-values ([0-9.e-]+) \(progressive\), ([0-9.]+) \(two-level\) and ([0-9.]+) \(sliders:2)");
  ASSERT_EQ(p.size(), 3u);
  ASSERT_TRUE(candidate("progressive").lr_p_value && candidate("two-level").lr_p_value && candidate("sliders:2").lr_p_value);
  expect_printed(p[0], *candidate("progressive").lr_p_value, "worn progressive p");
  expect_printed(p[1], *candidate("two-level").lr_p_value, "worn two-level p");
  expect_printed(p[2], *candidate("sliders:2").lr_p_value, "worn sliders:2 p");
  EXPECT_TRUE(std::none_of(R.warnings.begin(), R.warnings.end(), [](const std::string& w) { return w.find("model_selection") != std::string::npos; }))
      << "a BIC lower by less than 10 is no warning";
}

// The worn decay's progression length profiled (--element progressive --intervals profile).
TEST(ReadmeResults, TheWornDecaysProgressionProfile) {
  fit::FitOptions o;
  o.element = "progressive";
  o.profile = true;
  const auto R = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-worn.csv")}, o);
  ASSERT_EQ(R.element, "progressive");
  const auto& xp = R.params[4];
  ASSERT_TRUE(xp.profiled && xp.profile_lo && xp.profile_hi && xp.ci95);
  const auto v = captured(
      R"(progression length's 95 % profile interval is \[([0-9.]+), ([0-9.]+)\] m against\s+the reported Newey-West interval \[([0-9.]+), ([0-9.]+)\] m \(the white-noise Wald one is \[([0-9.]+), ([0-9.]+)\] m\))");
  ASSERT_EQ(v.size(), 6u);
  ASSERT_TRUE(xp.wald_se);
  expect_printed(v[0], *xp.profile_lo, "worn x_p profile low");
  expect_printed(v[1], *xp.profile_hi, "worn x_p profile high");
  expect_printed(v[2], (*xp.ci95)[0], "worn x_p Newey-West low");
  expect_printed(v[3], (*xp.ci95)[1], "worn x_p Newey-West high");
  expect_printed(v[4], xp.value - 1.959964 * *xp.wald_se, "worn x_p Wald low");
  expect_printed(v[5], xp.value + 1.959964 * *xp.wald_se, "worn x_p Wald high");
}

// "| set | hunting branch ends (steps) | speed ramp | limit cycle at 80 km/h (from above) | centre,
// 0.5 mm disturbance |": `wagon critical-speed` with its defaults on each base set.
TEST(ReadmeResults, CriticalSpeedTable) {
  const auto lines = readme_lines();
  size_t i = 0;
  while (i < lines.size() && lines[i].rfind("| set | hunting branch ends (steps)", 0) != 0) ++i;
  ASSERT_LT(i, lines.size()) << "the critical-speed table is missing from the manual";
  int rows = 0;
  for (i += 2; i < lines.size() && lines[i].rfind("|", 0) == 0; ++i, ++rows) {
    const auto c = cells(lines[i]);
    ASSERT_EQ(c.size(), 5u) << lines[i];
    std::string set = c[0].substr(0, c[0].find(' '));
    for (auto& ch : set) ch = static_cast<char>(std::tolower(ch));
    const auto R = test::critical_speed_of_set(set);
    std::smatch m;
    const std::string bracket = current(c[1]), ramp = current(c[2]), cycle = current(c[3]), centre = current(c[4]);
    // "90-100 km/h", or "none up to 160 km/h" for a set that does not hunt in the study's range.
    if (std::regex_search(bracket, m, std::regex(R"(^none up to ([0-9]+) km/h)"))) {
      EXPECT_FALSE(R.bracket_kmh.has_value()) << set << " bracket";
      ASSERT_FALSE(R.steps.empty());
      EXPECT_EQ(R.steps.front().speed_kmh, std::stod(m[1])) << set << " top speed";
    } else {
      ASSERT_TRUE(std::regex_search(bracket, m, std::regex(R"(^([0-9]+)-([0-9]+) km/h)"))) << bracket;
      ASSERT_TRUE(R.bracket_kmh.has_value()) << set;
      EXPECT_EQ((*R.bracket_kmh)[0], std::stod(m[1])) << set << " bracket";
      EXPECT_EQ((*R.bracket_kmh)[1], std::stod(m[2])) << set << " bracket";
    }
    if (ramp.rfind("none", 0) == 0) {
      EXPECT_FALSE(R.ramp_critical_kmh.has_value()) << set << " ramp";
    } else {
      ASSERT_TRUE(R.ramp_critical_kmh.has_value()) << set;
      expect_printed(ramp.substr(0, ramp.find(' ')), *R.ramp_critical_kmh, set + " ramp");
    }
    // "0.89 mm, 1.9 Hz" at 80 km/h, then optionally "; 1.14 mm, 2.6 Hz at 100 km/h".
    const auto semi = cycle.find(';');
    expect_cycle(cycle.substr(0, semi), step_at(R, 80), set + " at 80 km/h");
    if (semi != std::string::npos) {
      const std::string more = cycle.substr(semi + 1);
      ASSERT_TRUE(std::regex_search(more, m, std::regex(R"(at ([0-9]+) km/h)"))) << more;
      expect_cycle(more, step_at(R, std::stod(m[1])), set + " at " + m[1].str() + " km/h");
    }
    // "hunts from 100 km/h": the lowest step of the unbroken run of hunting steps from the top;
    // "no hunting": no step hunts from the centre's start.
    std::optional<double> lowest;
    for (const auto& b : R.steps) {  // from the top speed down
      if (!b.hunting_from_small) break;
      lowest = b.speed_kmh;
    }
    if (centre.rfind("no hunting", 0) == 0) {
      for (const auto& b : R.steps) EXPECT_FALSE(b.hunting_from_small) << set << " centre at " << b.speed_kmh << " km/h";
    } else {
      ASSERT_TRUE(std::regex_search(centre, m, std::regex(R"(hunts from ([0-9]+) km/h)"))) << centre;
      ASSERT_TRUE(lowest.has_value()) << set;
      EXPECT_EQ(*lowest, std::stod(m[1])) << set << " centre";
    }
  }
  EXPECT_EQ(rows, 4);
}

namespace fs = std::filesystem;

// The main job's chain: the joint fit of the three empty lateral decays and the longitudinal
// decay into the empty set, the loaded decay into the H2O set; returns the two sets' paths.
std::array<fs::path, 2> main_job_sets(const fs::path& dir) {
  const auto meas = [](const std::string& n) { return read_measurement(test::source_dir() / "measurements" / (n + ".csv")); };
  fit::FitOptions joint;
  joint.name = "lat-empty-decay-joint";
  fit::write_fit(fit::fit_tests({meas("lat-empty-decay-01"), meas("lat-empty-decay-02"), meas("lat-empty-decay-03")}, joint), dir);
  fit::write_fit(fit::fit_tests({meas("long-empty-decay-01")}, {}), dir);
  fit::write_fit(fit::fit_tests({meas("lat-loaded-decay-01")}, {}), dir);
  const fs::path params = test::source_dir() / "params";
  const auto empty = calib::regenerate(params / "hbbills311-empty.toml",
                                       {{dir / "lat-empty-decay-joint.json", std::nullopt}, {dir / "long-empty-decay-01.json", std::nullopt}}, false);
  io::write_param_file(dir / "hbbills311-empty-fitted.toml", empty.file, wagon::wagon_schema());
  const auto h2o = calib::regenerate(params / "hbbills311-h2o.toml", {{dir / "lat-loaded-decay-01.json", std::nullopt}}, false);
  io::write_param_file(dir / "hbbills311-h2o-fitted.toml", h2o.file, wagon::wagon_schema());
  return {dir / "hbbills311-empty-fitted.toml", dir / "hbbills311-h2o-fitted.toml"};
}

// "reproduce every lateral and longitudinal decay and both forced tests at the noise level (0.99
// to 1.1 x) only the worn link's decay is not reproduced (8.0 x ...: the set carries the
// joint fit's T0 = 2050 N": verify on the wagon as the main job runs it.
TEST(ReadmeResults, VerifyRatiosOfTheMainJob) {
  const auto dir = test::scratch_dir("readme-verify");
  const auto sets = main_job_sets(dir);
  const auto ratio = [](const calib::VerifyResult& v) { return v.residual_rms / v.noise_sigma; };
  double lo = 1e9, hi = 0;
  const std::vector<std::pair<int, std::string>> good = {
      {0, "lat-empty-decay-01"}, {0, "lat-empty-decay-02"}, {0, "lat-empty-decay-03"}, {0, "long-empty-decay-01"},
      {0, "lat-empty-forced-01"}, {1, "lat-loaded-decay-01"}, {1, "lat-loaded-forced-01"}};
  for (const auto& [set, name] : good) {
    const auto v = calib::verify_rig(sets[static_cast<size_t>(set)], test::source_dir() / "measurements" / (name + ".csv"));
    EXPECT_TRUE(v.consistent) << v.verdict;
    lo = std::min(lo, ratio(v)), hi = std::max(hi, ratio(v));
  }
  const auto r = captured(R"(at the noise level \(([0-9.]+) to ([0-9.]+) x\))");
  if (r.size() == 2) expect_printed(r[0], lo, "smallest verify ratio"), expect_printed(r[1], hi, "largest verify ratio");
  const auto worn = calib::verify_rig(sets[0], test::source_dir() / "measurements/lat-empty-decay-worn.csv");
  EXPECT_FALSE(worn.consistent) << worn.verdict;
  const auto w = captured(R"(only the worn link's decay is not reproduced \(([0-9.]+) x: the set carries the joint fit's T0 = ([0-9]+) N)");
  if (w.size() == 2) {
    expect_printed(w[0], ratio(worn), "worn link's verify ratio");
    expect_printed(w[1], wagon::Parameters::read(sets[0]).values().lateral.main.T0, "empty fitted set's lateral T0");
  }
  fs::remove_all(dir);
}

// "both fitted sets pass (4.0 kN against 15.6 kN empty at 120 km/h, 9.2 against 29.5 kN loaded",
// the base sets' "3.9 kN against 15.6 kN empty at 120 km/h, 8.5 against 29.5 kN loaded", and the
// brackets of the fitted sets beside their base sets: `verify --running` as the main job runs it.
TEST(ReadmeResults, VerifyAtSpeedOfTheMainJob) {
  const auto dir = test::scratch_dir("readme-running");
  const auto sets = main_job_sets(dir);
  calib::RunningVerifyOptions o;
  o.cache_dir = contact::contact_cache_dir();
  o.critical.threads = 2;
  calib::RunningVerifyResult R[2];
  for (size_t s = 0; s < 2; ++s) {
    R[s] = calib::verify_running(sets[s], o);
    ASSERT_TRUE(R[s].base.has_value());
    // Every run of both sets assessed, and every compared quantity has its base value beside it.
    for (const calib::RunningCheck* c : {&R[s].fitted, &*R[s].base}) {
      EXPECT_TRUE(c->runs_pass()) << R[s].verdict;
      EXPECT_EQ(c->cases.size(), 9u);
    }
    for (const auto& q : R[s].compared) EXPECT_TRUE(q.base.has_value()) << q.run << " " << q.quantity;
  }
  // The empty fitted set runs on a limit cycle at its admissible 120 km/h: refused; the loaded one
  // is acceptable.
  EXPECT_FALSE(R[0].passed) << R[0].verdict;
  EXPECT_EQ(R[0].verdict.rfind("NOT acceptable: every run of the procedure holds its EN 14363 limits", 0), 0u) << R[0].verdict;
  EXPECT_NE(R[0].verdict.find("; refused: "), std::string::npos) << R[0].verdict;
  EXPECT_TRUE(R[1].passed) << R[1].verdict;
  EXPECT_EQ(R[1].verdict.rfind("acceptable: ", 0), 0u) << R[1].verdict;
  const auto kN = [](const calib::RunningCheck& c) { return std::array<double, 2>{c.nominal().sumY_rms_max_kN, c.nominal().sumY_rms_limit_kN}; };
  const auto check = [&](const std::vector<std::string>& v, bool base, const std::string& what) {
    ASSERT_EQ(v.size(), 4u) << what << ": the manual's sentence is missing";
    for (size_t s = 0; s < 2; ++s) {
      const auto got = kN(base ? *R[s].base : R[s].fitted);
      expect_printed(v[2 * s], got[0], what + (s ? " loaded" : " empty") + " sum Y RMS");
      expect_printed(v[2 * s + 1], got[1], what + (s ? " loaded" : " empty") + " EN 14363 limit");
    }
  };
  check(captured(R"(sum Y RMS on the tangent run at the admissible speed ([0-9.]+) kN against ([0-9.]+) kN empty at 120 km/h, ([0-9.]+) against ([0-9.]+) kN loaded)"), false, "fitted");
  check(captured(R"(well below the EN 14363 limit \(([0-9.]+) kN against ([0-9.]+) kN empty at 120 km/h, ([0-9.]+) against ([0-9.]+) kN loaded)"), true, "base");
  const auto b = captured(R"(The empty fitted set's hunting branch ends where the base set's does \(([0-9]+)-([0-9]+) km/h)");
  // The loaded brackets: "the loaded fitted set's ends at A-B km/h against the base set's C-D
  // km/h", or (issue 49's loaded sets) "the loaded fitted set, like its base set, does not hunt up
  // to 160 km/h"; one of the two sentences.
  const bool loaded_hunts = std::regex_search(readme_text(), std::regex("the loaded fitted set's ends at"));
  const auto l = loaded_hunts ? captured(R"(the loaded fitted set's ends at ([0-9]+)-([0-9]+) km/h against the base set's ([0-9]+)-([0-9]+) km/h)")
                              : std::vector<std::string>{};
  // "the loaded fitted set, like its base set, does not hunt up to 160 km/h" (issue 49's loaded
  // sets), or the two brackets.
  const auto l0 = loaded_hunts ? std::vector<std::string>{} : captured(R"(the loaded fitted set, like its base set, does not hunt up to ([0-9]+) km/h)");
  EXPECT_TRUE(l.size() == 4 || l0.size() == 1) << "the manual's sentence on the loaded brackets is missing";
  if (l0.size() == 1) {
    EXPECT_FALSE(R[1].fitted.critical.bracket_kmh.has_value());
    EXPECT_FALSE(R[1].base->critical.bracket_kmh.has_value());
  }
  ASSERT_TRUE(R[0].fitted.critical.bracket_kmh && R[0].base->critical.bracket_kmh);
  if (b.size() == 2) {
    EXPECT_EQ(*R[0].fitted.critical.bracket_kmh, *R[0].base->critical.bracket_kmh);
    EXPECT_EQ((*R[0].fitted.critical.bracket_kmh)[0], std::stod(b[0]));
    EXPECT_EQ((*R[0].fitted.critical.bracket_kmh)[1], std::stod(b[1]));
  }
  if (l.size() == 4) {
    ASSERT_TRUE(R[1].fitted.critical.bracket_kmh && R[1].base->critical.bracket_kmh);
    EXPECT_EQ((*R[1].fitted.critical.bracket_kmh)[0], std::stod(l[0]));
    EXPECT_EQ((*R[1].fitted.critical.bracket_kmh)[1], std::stod(l[1]));
    EXPECT_EQ((*R[1].base->critical.bracket_kmh)[0], std::stod(l[2]));
    EXPECT_EQ((*R[1].base->critical.bracket_kmh)[1], std::stod(l[3]));
  }
  fs::remove_all(dir);
}

// docs/studies.md: "the ramp's critical speed is 90.5 km/h in all 24 of 24 samples ... Every sample
// hunts below the 120 km/h service speed (probability 1.0) ... sum Y RMS is 3.635 +- 0.001 kN
// against the 15.6 kN limit, most strongly rank-correlated with the lateral T0 (0.86)": the main
// job's own study file on the main job's fitted set, its samples counted here.
TEST(ReadmeResults, TheEmptyFittedSetsUncertaintyStudy) {
  const auto dir = test::scratch_dir("readme-study");
  main_job_sets(dir);
  std::string text = test::slurp(test::source_dir() / "studies" / "empty-fitted-uncertainty.toml");
  for (auto at = text.find("../fits/"); at != std::string::npos; at = text.find("../fits/")) text.erase(at, 8);
  test::write(dir / "study.toml", text);
  const study::Study st = study::read_study(dir / "study.toml");
  study::run_threads(st, dir / "out", 2, false, contact::contact_cache_dir(), [](int, int, int) {});
  const auto samples = study::read_samples(st, dir / "out");
  ASSERT_EQ(samples.size(), static_cast<size_t>(st.samples));
  const nlohmann::json j = study::summarise(st, samples);

  // "most rank-correlated with": the largest |rho| of all inputs, printed to its rounding.
  const auto strongest = [](const nlohmann::json& rho) {
    std::string best;
    for (auto it = rho.begin(); it != rho.end(); ++it)
      if (best.empty() || std::abs(it.value().get<double>()) > std::abs(rho[best].get<double>())) best = it.key();
    return best;
  };
  const auto& ramp = j["outputs"]["ramp_critical_kmh"];
  std::printf("ramp critical speed: mean %.3f, sd %.3f, 5-95 %% %.2f-%.2f km/h\n", ramp["mean"].get<double>(), ramp["sd"].get<double>(),
              ramp["q05"].get<double>(), ramp["q95"].get<double>());
  const auto& sy0 = j["outputs"]["nominal_sumY_rms_kN"];
  std::printf("sum Y RMS %.4f +- %.4f kN, limit %.3f kN, rho(T0) %s\n", sy0["mean"].get<double>(), sy0["sd"].get<double>(),
              j["outputs"]["nominal_sumY_limit_kN"]["mean"].get<double>(), sy0["rank_correlation"].dump().c_str());
  // Either "is 90.5 km/h in all 24 of 24 samples" (one value: no spread, no rank correlation) or
  // "is A km/h in N of M samples and B in K (mean, sd, 5-95 %, most rank-correlated with ...)".
  const auto all = captured(R"(the ramp's critical speed is ([0-9.]+) km/h in all ([0-9]+) of ([0-9]+) samples)");
  if (all.size() == 3) {
    for (const auto& r : samples) {
      ASSERT_TRUE(r.ok) << r.message;
      EXPECT_NEAR(r.outputs.at("ramp_critical_kmh"), std::stod(all[0]), 1e-6);
    }
    EXPECT_EQ(std::stoi(all[1]), st.samples);
    EXPECT_EQ(std::stoi(all[2]), st.samples);
    EXPECT_EQ(ramp["sd"].get<double>(), 0.0);
  } else {
    const auto c = captured(R"(the ramp's critical speed is ([0-9.]+) km/h in ([0-9]+) of ([0-9]+) samples and ([0-9.]+) in ([0-9]+) \(mean ([0-9.]+), sd ([0-9.]+), 5-95 % ([0-9.]+)-([0-9.]+) km/h, most rank-correlated with the lateral k1, ([0-9.]+);)");
    ASSERT_EQ(c.size(), 10u);
    int at_first = 0, at_second = 0;
    for (const auto& r : samples) {
      ASSERT_TRUE(r.ok) << r.message;
      const double v = r.outputs.at("ramp_critical_kmh");
      at_first += std::abs(v - std::stod(c[0])) < 1e-6;
      at_second += std::abs(v - std::stod(c[3])) < 1e-6;
    }
    EXPECT_EQ(at_first, std::stoi(c[1]));
    EXPECT_EQ(std::stoi(c[2]), st.samples);
    EXPECT_EQ(at_second, std::stoi(c[4]));
    expect_printed(c[5], ramp["mean"], "study ramp mean");
    expect_printed(c[6], ramp["sd"], "study ramp sd");
    expect_printed(c[7], ramp["q05"], "study ramp 5 %");
    expect_printed(c[8], ramp["q95"], "study ramp 95 %");
    EXPECT_EQ(strongest(ramp["rank_correlation"]), "suspension.lateral.k1");
    expect_printed(c[9], ramp["rank_correlation"]["suspension.lateral.k1"], "study ramp rank correlation with lateral k1");
  }

  const auto h = captured(R"(hunts below the 120 km/h service speed \(probability ([0-9.]+)\))");
  if (h.size() == 1) expect_printed(h[0], j["probability_hunting_below_service"], "probability of hunting below service");
  const auto y = captured(R"(sum Y RMS is ([0-9.]+) \+- ([0-9.]+) kN against the ([0-9.]+) kN limit, most strongly rank-correlated with the lateral T0 \(([0-9.]+)\))");
  ASSERT_EQ(y.size(), 4u);
  const auto& sy = j["outputs"]["nominal_sumY_rms_kN"];
  expect_printed(y[0], sy["mean"], "study sum Y RMS mean");
  expect_printed(y[1], sy["sd"], "study sum Y RMS sd");
  expect_printed(y[2], j["outputs"]["nominal_sumY_limit_kN"]["mean"], "study sum Y limit");
  EXPECT_EQ(strongest(sy["rank_correlation"]), "suspension.lateral.T0");
  expect_printed(y[3], sy["rank_correlation"]["suspension.lateral.T0"], "study sum Y rank correlation with lateral T0");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
