#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <sstream>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "calib/regen.hpp"
#include "calib/verify.hpp"
#include "cli_util.hpp"
#include "fit/fit.hpp"
#include "fit/result_json.hpp"
#include "fit/element_sim.hpp"
#include "fit/synth.hpp"
#include "io/text_file.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::calib {
namespace {
namespace fs = std::filesystem;

const fs::path kEmpty = test::source_dir() / "params/hbbills311-empty.toml";

std::string fmt_g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// Rig data synthesised from a known link on the empty wagon's rig mass (a quarter of the body)
// -> fit -> regen -> the regenerated set holds the known values within the fit's intervals ->
// verify on the whole wagon reports residuals at the noise level.
TEST(RoundTrip, SynthesiseFitRegenVerify) {
  const auto dir = test::scratch_dir("roundtrip");
  const LinkParams<double> truth{2.3e5, 1.7e6, 2200.0, 900.0};
  const test::SynthCase c{"rt-lat", 13563.0 / 4, truth, 0.05, 50e-6, 2.5e-3};
  fs::create_directories(dir / "meas");
  const Measurement m = read_measurement(test::write_decay(dir / "meas", c, 77));
  const auto f = fit::fit_tests({m}, {});
  ASSERT_TRUE(f.converged);
  // Never into the measurements' folder: that would replace the sidecar.
  EXPECT_THROW(fit::write_fit(f, dir / "meas"), Error);
  fit::write_fit(f, dir);
  const auto r = regenerate(kEmpty, {{dir / "rt-lat.json", std::nullopt}}, false);
  io::write_param_file(dir / "fitted.toml", r.file, wagon::wagon_schema());
  const auto P = wagon::Parameters::read(dir / "fitted.toml");
  const double got[4] = {P.values().lateral.main.k, P.values().lateral.main.k1, P.values().lateral.main.T0, P.values().lateral.main.c};
  const double want[4] = {truth.k, truth.k1, truth.T0, truth.c};
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(f.params[i].ci95.has_value());
    EXPECT_EQ(got[i], f.params[i].value);
    EXPECT_LE((*f.params[i].ci95)[0], want[i]) << f.params[i].name;
    EXPECT_GE((*f.params[i].ci95)[1], want[i]) << f.params[i].name;
  }
  // k, k1, T0, c, and the link's own laws at the record's load restated (mu = T0 / N, l = N / k).
  EXPECT_EQ(r.changes.size(), 6u);
  const double N_rec = f.loads.at(0);
  EXPECT_DOUBLE_EQ(P.values().lateral.mu, f.params[2].value / N_rec);
  EXPECT_DOUBLE_EQ(P.values().lateral.pendulum_length, N_rec / f.params[0].value);
  EXPECT_NE(r.file.sources.at("suspension.lateral.T0").find("rt-lat.json"), std::string::npos);
  EXPECT_NE(r.file.meta.at("base").find(io::sha256_file(kEmpty)), std::string::npos);
  // Updated in place: the base's description no longer says the links are unfitted, and the
  // [sources] keys stand in the base file's order (read from both files' text), so that the
  // regenerated set diffs against its base line for line.
  EXPECT_EQ(r.file.meta.at("description").find("links not yet fitted"), std::string::npos) << r.file.meta.at("description");
  EXPECT_NE(r.file.meta.at("description").find("links regenerated from fits"), std::string::npos);
  auto source_keys = [](const fs::path& file) {
    std::vector<std::string> keys;
    std::istringstream in(test::slurp(file));
    bool inside = false;
    for (std::string l; std::getline(in, l);) {
      if (!l.empty() && l[0] == '[') inside = l.rfind("[sources]", 0) == 0;
      else if (inside && !l.empty() && l[0] == '"') keys.push_back(l.substr(1, l.find('"', 1) - 1));
    }
    return keys;
  };
  auto base_keys = source_keys(kEmpty);
  const auto new_keys = source_keys(dir / "fitted.toml");
  ASSERT_GT(base_keys.size(), 40u);
  // The restated laws are keys new to the file: after the base's, in the order written.
  base_keys.insert(base_keys.end(), {"suspension.lateral.mu", "suspension.lateral.pendulum_length"});
  EXPECT_EQ(new_keys, base_keys);
  const auto v = verify_rig(dir / "fitted.toml", dir / "meas/rt-lat.csv");
  EXPECT_TRUE(v.consistent) << v.verdict;
  EXPECT_LT(v.residual_rms / v.noise_sigma, 1.2) << v.verdict;
  EXPECT_GT(v.events, 2);
  fs::remove_all(dir);
}

// A decay record of a richer link from the independent simulator (tests/fit/element_sim.hpp,
// not the solvers under test) on the empty wagon's rig mass: DIR/meas/NAME.csv.
fs::path richer_record(const fs::path& dir, const std::string& name, const std::vector<test::SimBranch>& br, double x_p = 0) {
  fs::create_directories(dir / "meas");
  const double m = 13563.0 / 4, k = 2.3e5, c = 900, x0 = 0.012, rate = 200, t_rel = 0.5;
  std::vector<double> tau;
  for (int i = 0; i <= 9 * 200; ++i) tau.push_back(i / rate - t_rel);
  const auto x = test::simulate(m, k, c, br, x0, tau, 2e-6, x_p);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 20e-6);
  std::ostringstream csv;
  csv << "t,x\n";
  for (size_t i = 0; i < x.size(); ++i) csv << fmt_g(tau[i] + t_rel) << "," << fmt_g((x[i] + 0.002 + noise(rng)) * 1e3) << "\n";
  return test::write_decay_recording(dir / "meas", name, m, csv.str());
}

// Each richer element the wagon carries: its record fitted with that element -> regen writes the
// element and its keys -> the wagon reads them -> the whole wagon re-simulates the rig test to
// the noise (the wagon's Suspension against the record of an independent simulator).
TEST(RoundTrip, RicherLinksFitRegenVerify) {
  const auto dir = test::scratch_dir("roundtrip-richer");
  struct Case {
    std::string element, key;  // the wagon key that carries the element
    std::vector<test::SimBranch> br;
    double x_p;
  };
  // A rounded link (issue 45): 96 equal branches with slip displacements spread evenly over 0.2 to
  // 2.4 mm, the iwan element's continuum in the limit (carried by the wagon as 8 branches).
  std::vector<test::SimBranch> rounded;
  for (int i = 0; i < 96; ++i) {
    const double k1 = 2200.0 / 1.3e-3 / 96, r = 0.2e-3 + 2.2e-3 * (i + 0.5) / 96;
    rounded.push_back({k1, k1 * r, k1 * r});
  }
  for (const Case& c : {Case{"sliders:2", "T0_2", {{1.1e6, 700, 700}, {6.0e5, 1500, 1500}}, 0.0},
                        Case{"two-level", "T0s", {{1.7e6, 4400, 2200}}, 0.0}, Case{"progressive", "x_p", {{1.7e6, 2200, 2200}}, 0.015},
                        Case{"iwan", "spread", rounded, 0.0}}) {
    const std::string name = c.element == "sliders:2" ? "two-slider" : c.element;
    const auto rec = richer_record(dir, name, c.br, c.x_p);
    fit::FitOptions o;
    o.element = c.element;
    const auto f = fit::fit_tests({read_measurement(rec)}, o);
    ASSERT_TRUE(f.converged) << c.element << ": " << f.termination;
    ASSERT_EQ(f.element, c.element);
    fit::write_fit(f, dir);
    const auto r = regenerate(kEmpty, {{dir / (name + ".json"), std::nullopt}}, false);
    io::write_param_file(dir / "fitted.toml", r.file, wagon::wagon_schema());
    EXPECT_NE(test::slurp(dir / "fitted.toml").find("element = \"" + c.element + "\""), std::string::npos) << c.element;
    EXPECT_GT(r.file.values.at("suspension.lateral").at(c.key), 0.0) << c.element;
    const auto P = wagon::Parameters::read(dir / "fitted.toml");
    const auto& L = P.values().lateral;
    EXPECT_EQ(L.extra_branches.size(), c.element == "iwan" ? 0 : c.br.size() - 1) << c.element;
    EXPECT_EQ(L.spread > 0, c.element == "iwan");
    EXPECT_EQ(L.breakaway > 1, c.element == "two-level");
    EXPECT_EQ(std::isfinite(L.x_p), c.element == "progressive");
    if (c.element == "two-level") {
      // With --allow-weak an unbounded kinetic limit keeps the base set's link T0 (its wagon key).
      fit::FitResult weak = f;
      weak.name = "weak-two-level";
      weak.params[3].identifiable = false;
      fit::write_fit(weak, dir);
      const auto rw = regenerate(kEmpty, {{dir / "weak-two-level.json", std::nullopt}}, true);
      const auto base = io::read_param_file(kEmpty, wagon::wagon_schema());
      EXPECT_EQ(rw.file.get_or_default(wagon::wagon_schema(), "suspension.lateral", "T0"),
                base.get_or_default(wagon::wagon_schema(), "suspension.lateral", "T0"));
      EXPECT_EQ(rw.file.values.at("suspension.lateral").at("T0s"), weak.params[2].value);
    }
    const auto v = verify_rig(dir / "fitted.toml", rec);
    std::printf("%s: the whole wagon against the record, residual RMS / noise %.3f\n", c.element.c_str(), v.residual_rms / v.noise_sigma);
    EXPECT_TRUE(v.consistent) << c.element << ": " << v.verdict;
    EXPECT_LT(v.residual_rms / v.noise_sigma, 1.2) << c.element << ": " << v.verdict;
  }
  // A coulomb fit (the bundled healthy decay 02) regenerated over the iwan set: one slider again.
  fit::write_fit(fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-02.csv")}, {}), dir);
  const auto r2 = regenerate(dir / "fitted.toml", {{dir / "lat-empty-decay-02.json", std::nullopt}}, false);
  EXPECT_EQ(r2.file.values.at("suspension.lateral").at("spread"), 0.0);
  EXPECT_FALSE(r2.file.choices.count("suspension.lateral") && r2.file.choices.at("suspension.lateral").count("element"));
  fs::remove_all(dir);
}

// A link behind a play of 2 mm (element clearance) in a forced test from the independent penalty
// simulator (tests/fit/element_sim.hpp): fitted with clearance to its noise, regenerated into the
// wagon's gap key, and the wagon's link (its own play operator, wagon/suspension.cpp) driven along
// the record reproduces it to the noise. A decay of such a link ends rattling inside the play,
// which the noise estimate of a decay takes for noise: the forced test is where a play is measured.
TEST(RoundTrip, PlayLinkForcedFitRegenVerify) {
  const auto dir = test::scratch_dir("roundtrip-play");
  const double k = 2.3e5, k1 = 1.7e6, T0 = 2200, c = 900, gap = 0.002, A = 0.008, f0 = 0.5, rate = 200;
  std::vector<double> t, x, v;
  for (int i = 0; i <= 10 * 200; ++i) {
    const double ti = i / rate, w = 2 * std::numbers::pi * f0;
    t.push_back(ti), x.push_back(A * std::sin(w * ti)), v.push_back(A * w * std::cos(w * ti));
  }
  const auto F = test::simulate_play_forced({k, k1, T0, gap, 1e4 * (k + k1)}, c, x, v);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> noise(0.0, 30.0);
  std::ostringstream csv;
  csv << "t,x,F\n";
  for (size_t i = 0; i < t.size(); ++i) csv << fmt_g(t[i]) << "," << fmt_g(x[i] * 1e3) << "," << fmt_g(F[i] + noise(rng)) << "\n";
  fs::create_directories(dir / "meas");
  test::write(dir / "meas/play.csv", csv.str());
  test::write(dir / "meas/play.toml", "[test]\nname = \"play\"\nkind = \"forced\"\ndirection = \"lateral\"\n\n[rig]\nmass = 3390.75\n\n"
                                      "[channels]\ntime = \"t\"\ndisplacement = \"x\"\nforce = \"F\"\n\n[units]\ntime = \"s\"\n"
                                      "displacement = \"mm\"\nforce = \"N\"\n");
  fit::FitOptions o;
  o.element = "clearance";
  const auto f = fit::fit_tests({read_measurement(dir / "meas/play.csv")}, o);
  ASSERT_EQ(f.element, "clearance");
  const auto value = [&](const std::string& n) { return std::find_if(f.params.begin(), f.params.end(), [&](const auto& p) { return p.name == n; }); };
  std::printf("play link, forced: gap %.4g +- %.2g mm (truth 2), T0 %.5g +- %.2g N (truth 2200), rms/noise %.3f, %s\n", value("gap")->value * 1e3,
              value("gap")->std_error.value_or(0) * 1e3, value("T0")->value, value("T0")->std_error.value_or(0), f.residual_rms / f.noise_sigma,
              f.outcome.c_str());
  EXPECT_TRUE(f.converged) << f.termination;
  EXPECT_LT(f.residual_rms / f.noise_sigma, 1.1);
  EXPECT_NEAR(value("gap")->value, gap, 3 * *value("gap")->std_error);
  EXPECT_NEAR(value("T0")->value, T0, 3 * *value("T0")->std_error);
  fit::write_fit(f, dir);
  const auto r = regenerate(kEmpty, {{dir / "play.json", std::nullopt}}, false);
  io::write_param_file(dir / "play.toml", r.file, wagon::wagon_schema());
  EXPECT_NE(test::slurp(dir / "play.toml").find("element = \"clearance\""), std::string::npos);
  EXPECT_DOUBLE_EQ(wagon::Parameters::read(dir / "play.toml").values().lateral.gap, value("gap")->value);
  const auto vr = verify_rig(dir / "play.toml", dir / "meas/play.csv");
  std::printf("play link: the wagon's link along the record, residual RMS / noise %.3f\n", vr.residual_rms / vr.noise_sigma);
  EXPECT_TRUE(vr.consistent) << vr.verdict;
  EXPECT_LT(vr.residual_rms / vr.noise_sigma, 1.2) << vr.verdict;
  fs::remove_all(dir);
}

// A four-branch link (sliders:4, Piotrowski's longitudinal element) in a forced test from the
// independent simulator (25 mm, 0.25 Hz: every branch breaks away on every cycle): the fit ends
// below coulomb's cost; regen refuses branches the data do not bound, and maps the four branches
// onto the wagon's keys, read back by the wagon. (The fit does not reach the truth here: its
// cost stays some three times the noise's, a local optimum; said in docs/fitting.md.)
TEST(RoundTrip, FourSliderForcedFitRegenerated) {
  const auto dir = test::scratch_dir("roundtrip-four");
  const std::vector<test::SimBranch> four = {{1.0e6, 300, 300}, {6.0e5, 600, 600}, {4.0e5, 1000, 1000}, {3.0e5, 1500, 1500}};
  const double k = 2.08e5, c = 850, A = 0.025, f0 = 0.25, rate = 100;
  Measurement M;
  M.name = "four-slider", M.kind = TestKind::forced, M.direction = Direction::lateral, M.mass = 3391, M.sample_rate = rate;
  std::vector<double> v;
  for (int i = 0; i <= 12 * 100; ++i) {
    const double t = i / rate, w = 2 * std::numbers::pi * f0;
    M.t.push_back(t), M.x.push_back(A * std::sin(w * t)), v.push_back(A * w * std::cos(w * t));
  }
  const auto F = test::simulate_forced(k, c, four, M.x, v, 0.0);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 30.0);
  for (double Fi : F) M.force.push_back(Fi + noise(rng));
  fit::FitOptions o;
  o.element = "sliders:4";
  fit::FitResult fr = fit::fit_tests({M}, o);
  ASSERT_EQ(fr.element, "sliders:4");
  ASSERT_EQ(fr.element_candidates.size(), 2u);  // coulomb, then sliders:4
  const auto& cand = fr.element_candidates;
  std::printf("four branches, forced: coulomb cost %.6g, sliders:4 cost %.6g (%s)\n", cand[0].cost, cand[1].cost, fr.termination.c_str());
  // The start with coulomb embedded (its branch and three hundredth-springs) cannot end above it.
  EXPECT_TRUE(cand[1].converged) << cand[1].termination;
  EXPECT_LT(cand[1].cost, cand[0].cost);
  fit::write_fit(fr, dir);
  const bool all_identified = std::all_of(fr.params.begin(), fr.params.end(), [](const auto& p) { return p.identifiable; });
  if (!all_identified) {
    // A branch the data do not bound is refused, also with --allow-weak (the base has no such branch).
    try {
      regenerate(kEmpty, {{dir / "four-slider.json", std::nullopt}}, true);
      ADD_FAILURE() << "an unidentified fourth-branch fit was taken into the set";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not even with --allow-weak"), std::string::npos) << e.what();
    }
  }
  // Regen's mapping of the four branches into the wagon's keys, whatever the fit's identifiability
  // (the wagon's four-branch dynamics: WagonRig.SeveralSliderBranchesMatchTheExactNBranchElement).
  for (auto& p : fr.params) p.identifiable = true;
  fr.model_mismatch = false;
  fr.converged = true;
  fit::write_fit(fr, dir);
  const auto r = regenerate(kEmpty, {{dir / "four-slider.json", std::nullopt}}, false);
  io::write_param_file(dir / "four.toml", r.file, wagon::wagon_schema());
  EXPECT_NE(test::slurp(dir / "four.toml").find("element = \"sliders:4\""), std::string::npos);
  const auto L = wagon::Parameters::read(dir / "four.toml").values().lateral;
  ASSERT_EQ(L.extra_branches.size(), 3u);
  auto value = [&](const std::string& n) {
    return std::find_if(fr.params.begin(), fr.params.end(), [&](const auto& p) { return p.name == n; })->value;
  };
  EXPECT_DOUBLE_EQ(L.main.T0, value("T0"));
  for (int b = 0; b < 3; ++b) {
    EXPECT_DOUBLE_EQ(L.extra_branches[b].first, value("k1_" + std::to_string(b + 2))) << b;
    EXPECT_DOUBLE_EQ(L.extra_branches[b].second, value("T0_" + std::to_string(b + 2))) << b;
  }
  fs::remove_all(dir);
}

// The set fitted to a decay reproduces the forced test of the same link on the wagon's link
// element (the recording starts mid-cycle: the element starts from the estimated branch force).
// The empty set regenerated from the fit of the healthy bundled decay 02: dir / "set.toml".
fs::path set_from_decay_02(const fs::path& dir) {
  const auto f = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-02.csv")}, {});
  fit::write_fit(f, dir);
  const auto r = regenerate(kEmpty, {{dir / "lat-empty-decay-02.json", std::nullopt}}, false);
  io::write_param_file(dir / "set.toml", r.file, wagon::wagon_schema());
  return dir / "set.toml";
}

TEST(Verify, ForcedTestAgainstADecayFittedSet) {
  const auto dir = test::scratch_dir("vforced");
  const auto v = verify_rig(set_from_decay_02(dir), test::source_dir() / "measurements/lat-empty-forced-01.csv");
  EXPECT_TRUE(v.consistent) << v.verdict;
  EXPECT_LT(v.residual_rms / v.noise_sigma, 1.3) << v.verdict;
  fs::remove_all(dir);
}

// verify must also say no: the worn link (it slips at about 1930 N) against the set regenerated
// from a healthy decay (T0 = 2050 N) is not reproduced at the noise level (the manual reports
// 8.0 x the noise with the joint fit's set), while that same set reproduces the healthy decay.
TEST(Verify, TheWornLinkIsInconsistentWithTheHealthySet) {
  const auto dir = test::scratch_dir("vworn");
  const fs::path set = set_from_decay_02(dir);
  const auto worn = verify_rig(set, test::source_dir() / "measurements/lat-empty-decay-worn.csv");
  EXPECT_FALSE(worn.consistent) << worn.verdict;
  EXPECT_GT(worn.residual_rms / worn.noise_sigma, 3.0) << worn.verdict;
  const auto healthy = verify_rig(set, test::source_dir() / "measurements/lat-empty-decay-03.csv");
  EXPECT_TRUE(healthy.consistent) << healthy.verdict;
  fs::remove_all(dir);
}

TEST(Regen, RefusesEveryMismatchAndNeverTouchesTheBase) {
  const auto dir = test::scratch_dir("refuse");
  const std::string before = test::slurp(kEmpty);
  auto fit_of = [&](const std::string& n, fit::FitOptions o = {}) {
    auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements" / (n + ".csv"))}, o);
    fit::write_fit(r, dir);
    return dir / (r.name + ".json");
  };
  const auto expect_refused = [&](std::vector<FitInput> in, const std::string& needle, bool weak = false) {
    try {
      regenerate(kEmpty, in, weak);
      ADD_FAILURE() << "not refused: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_refused({{fit_of("lat-empty-decay-02"), "longitudinal"}}, "was given for the longitudinal slot");
  expect_refused({{fit_of("lat-loaded-decay-01"), std::nullopt}}, "load state mismatch");
  fit::FitOptions one;
  one.max_iterations = 1;
  one.starts = 1;
  const auto stopped = dir / "stopped";
  {
    auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-01.csv")}, one);
    ASSERT_FALSE(r.converged);
    r.name = "stopped";
    fit::write_fit(r, dir);
  }
  expect_refused({{dir / "stopped.json", std::nullopt}}, "did not converge");
  expect_refused({{fit_of("lat-empty-decay-small"), std::nullopt}}, "not identifiable");
  expect_refused({{fit_of("lat-empty-decay-02"), std::nullopt}, {fit_of("lat-empty-decay-03"), std::nullopt}}, "a second fit");
  // --allow-weak: the identifiable c is taken, k, k1 and T0 keep their base values.
  const auto weak = regenerate(kEmpty, {{dir / "lat-empty-decay-small.json", std::nullopt}}, true);
  ASSERT_EQ(weak.changes.size(), 1u);
  EXPECT_EQ(weak.changes[0].key, "suspension.lateral.c");
  EXPECT_EQ(test::slurp(kEmpty), before);
  // Through the command line: clear message, exit 1, no output file.
  const auto run = test::uicfit("regen --base " + kEmpty.string() + " --fit " + (dir / "lat-empty-decay-small.json").string() +
                                " --out " + (dir / "out.toml").string());
  EXPECT_EQ(run.status, 1) << run.out;
  EXPECT_NE(run.out.find("not identifiable"), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(dir / "out.toml"));
  const auto same = test::uicfit("regen --base " + kEmpty.string() + " --fit " + (dir / "lat-empty-decay-02.json").string() +
                                 " --out " + kEmpty.string());
  EXPECT_NE(same.status, 0);
  EXPECT_EQ(test::slurp(kEmpty), before);
  fs::remove_all(dir);
}

// Killed mid-way, a batch leaves every output it wrote complete and readable (atomic writes). The
// kill is deterministic: a watcher kills the batch as soon as the k-th fit's JSON has appeared
// (k = 2, 5, 9), while later fits are being computed and written; then every JSON and TOML
// output present must parse completely, at least k of each must be there, and nothing else but
// a hidden temporary of the write in progress.
TEST(Interrupted, KilledRunLeavesCompleteOutputs) {
  const auto dir = test::scratch_dir("kill");
  std::vector<std::string> inputs;
  for (int i = 0; i < 30; ++i) {
    test::SynthCase c{"k" + std::to_string(i), 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05};
    fs::create_directories(dir / "in");
    inputs.push_back(test::write_decay(dir / "in", c, i).string());
  }
  auto count = [](const fs::path& out, const std::string& ext) {
    int n = 0;
    if (fs::exists(out))
      for (const auto& e : fs::directory_iterator(out)) {
        const std::string name = e.path().filename().string();
        n += name[0] != '.' && e.path().extension() == ext;
      }
    return n;
  };
  for (int k : {2, 5, 9}) {
    const fs::path out = dir / ("out" + std::to_string(k));
    const pid_t pid = fork();
    if (pid == 0) {
      std::vector<char*> argv;
      std::string bin = UICFIT_BINARY, cmd = "fit", o = "--out", od = out.string(), q = "--quiet";
      argv = {bin.data(), cmd.data(), o.data(), od.data(), q.data()};
      for (auto& s : inputs) argv.push_back(s.data());
      argv.push_back(nullptr);
      const int devnull = open("/dev/null", O_WRONLY);
      dup2(devnull, 1), dup2(devnull, 2);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
    bool exited = false;
    for (int polls = 0; polls < 120000 && count(out, ".json") < k; ++polls) {
      int st;
      if (waitpid(pid, &st, WNOHANG) == pid) {
        exited = true;
        break;
      }
      usleep(500);
    }
    ASSERT_FALSE(exited) << "the batch ended before its " << k << "th output";
    kill(pid, SIGKILL);
    int st;
    waitpid(pid, &st, 0);
    ASSERT_TRUE(WIFSIGNALED(st)) << "the batch was not killed mid-way";
    int json = 0, toml = 0;
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(".", 0) == 0) {
        EXPECT_NE(name.find(".tmp."), std::string::npos) << "unexpected hidden file " << name;
        continue;
      }
      if (e.path().extension() == ".json") {
        EXPECT_NO_THROW({ const auto j = nlohmann::json::parse(test::slurp(e.path())); (void)j; }) << name;
        ++json;
      } else if (e.path().extension() == ".toml") {
        EXPECT_NO_THROW({ const auto t = toml::parse(test::slurp(e.path())); (void)t; }) << name;
        ++toml;
      } else {
        ADD_FAILURE() << "unexpected output " << name;
      }
    }
    std::printf("killed after the %dth output: %d complete JSON, %d complete TOML files\n", k, json, toml);
    EXPECT_GE(json, k);
    EXPECT_GE(toml, k - 1);  // the k-th fit's TOML may be the write the kill interrupted
    EXPECT_LT(json, 30);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::calib
