// The wagon running at speed: symmetry invariants, curving direction, loads, continuation, and
// the track and speed inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include "common/error.hpp"
#include "test_util.hpp"
#include "wagon/running.hpp"

namespace uicfit::wagon {
namespace {

Parameters empty() { return Parameters::read(test::source_dir() / "params/hbbills311-empty.toml"); }

RunSettings settings(const Parameters& P, double V_kmh, double duration) {
  RunSettings rs = running_settings(P.values(), contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
  rs.speed = SpeedProfile::constant(V_kmh / 3.6);
  rs.duration = duration;
  rs.rate = 100;
  rs.opt.rtol = 1e-8, rs.opt.atol = 1e-11, rs.opt.stiff = true, rs.opt.max_step = 0.01;
  return rs;
}

double mean(const std::vector<double>& x, size_t from) {
  double s = 0;
  for (size_t i = from; i < x.size(); ++i) s += x[i];
  return s / static_cast<double>(x.size() - from);
}

TEST(WagonRunning, CentredStartOnIdealTangentTrackStaysCentred) {
  const auto P = empty();
  const FreightWagon w(P);
  const auto tr = w.run(settings(P, 120, 10));
  for (const char* c : {"ws_u_1", "ws_u_2", "ws_yaw_1", "body_y", "yaw", "roll", "sumY_1"})
    for (double v : tr.series(c)) ASSERT_EQ(v, 0.0) << c;
  // Running centred, the wheels carry their static loads.
  const auto S = w.static_equilibrium();
  EXPECT_NEAR(tr.series("Q_1L").back(), S.wheel_load[0], 1e-6 * S.wheel_load[0]);
  EXPECT_NEAR(tr.series("Q_2R").back(), S.wheel_load[3], 1e-6 * S.wheel_load[3]);
}

// EN 14363's Y: the force of the wheel on the rail, positive outward. A wheelset started 6 mm to
// the left (y up to the left) leans on the left rail: Y on the left wheel is positive; the sum Y
// (the wheelset's force on the track, +y) is positive too.
TEST(WagonRunning, WheelsetPressedAgainstTheLeftRailGivesPositiveYOnTheLeftWheel) {
  const auto P = empty();
  const FreightWagon w(P);
  auto rs = settings(P, 60, 0.02);
  rs.y0 = {0.006, 0.006};
  const auto tr = w.run(rs);
  EXPECT_GT(tr.series("Y_1L").front(), 1e3);
  EXPECT_GT(tr.series("Y_1L").front(), std::abs(tr.series("Y_1R").front()));
  EXPECT_GT(tr.series("sumY_1").front(), 1e3);
  EXPECT_GT(tr.series("YQ_1L").front(), 0.0);
}

TEST(WagonRunning, MirroredInitialConditionsGiveMirroredResponses) {
  const auto P = empty();
  const FreightWagon w(P);
  auto a = settings(P, 100, 4), b = a;
  a.y0 = {0.004, -0.001}, b.y0 = {-0.004, 0.001};
  const auto A = w.run(a), B = w.run(b);
  double peak = 0;
  // Lateral quantities change sign; a longitudinal box force moves to the mirrored box.
  const std::tuple<const char*, const char*, double> pairs[] = {
      {"ws_u_1", "ws_u_1", -1}, {"ws_u_2", "ws_u_2", -1}, {"ws_yaw_1", "ws_yaw_1", -1}, {"body_y", "body_y", -1},
      {"yaw", "yaw", -1},       {"roll", "roll", -1},     {"sumY_1", "sumY_1", -1},     {"F_lat_1", "F_lat_2", -1},
      {"F_long_2", "F_long_1", 1}, {"Q_1L", "Q_1R", 1},   {"YQ_2R", "YQ_2L", 1}};
  for (const auto& [ca, cb, sign] : pairs) {
    const auto x = A.series(ca), y = B.series(cb);
    double scale = 0;
    for (double v : x) scale = std::max(scale, std::abs(v));
    for (size_t i = 0; i < x.size(); ++i) ASSERT_NEAR(x[i], sign * y[i], 1e-5 * scale) << ca << " at " << i;
    if (std::string(ca) == "ws_u_1") peak = scale;
  }
  EXPECT_GT(peak, 0.003);  // it did move
}

// On a left curve without cant the unbalanced acceleration a = V^2 / R pushes the wheelsets
// towards the outer (right) rail; a right curve mirrors it. In the mean over a steady run the
// links carry the body's share, sum F_lat = -M a, and the rails the whole wagon's,
// sum Y = (M + 2 m_w) a; with the balancing cant both vanish.
TEST(WagonRunning, CurvingPushesOutwardAndCantBalancesIt) {
  const auto P = empty();
  const FreightWagon w(P);
  const double V = 60 / 3.6, R = 600, a = V * V / R;
  auto left = settings(P, 60, 8), right = left, balanced = left;
  left.track.design = Alignment(1 / R, 0.0), right.track.design = Alignment(-1 / R, 0.0);
  balanced.track.design = Alignment(1 / R, V * V / (R * WagonParams::g));
  const auto L = w.run(left), Rr = w.run(right), B = w.run(balanced);
  const size_t from = L.rows.size() / 2;
  auto links = [&](const WagonTrace& t) {
    double s = 0;
    for (int i = 1; i <= 4; ++i) s += mean(t.series("F_lat_" + std::to_string(i)), from);
    return s;
  };
  auto rails = [&](const WagonTrace& t) { return mean(t.series("sumY_1"), from) + mean(t.series("sumY_2"), from); };
  const double M = w.body().inertia().mass, m = P.values().wheelset_mass;
  EXPECT_NEAR(links(L), -M * a, 0.03 * M * a);
  // sum Y is the wheelsets' force on the track: outward (to the right, -y) on a left curve.
  EXPECT_NEAR(rails(L), -(M + 2 * m) * a, 0.03 * (M + 2 * m) * a);
  EXPECT_NEAR(links(Rr), M * a, 0.03 * M * a);
  EXPECT_LT(std::abs(links(B)), 0.03 * M * a);
  EXPECT_LT(std::abs(rails(B)), 0.03 * (M + 2 * m) * a);
  EXPECT_LT(mean(L.series("ws_u_1"), from), 0.0);  // the leading wheelset runs towards the outer rail
  EXPECT_NEAR(mean(L.series("ws_u_1"), from), -mean(Rr.series("ws_u_1"), from), 1e-6);
  // The outer (right) wheel of the leading wheelset carries more than the inner one.
  EXPECT_GT(mean(L.series("Q_1R"), from), mean(L.series("Q_1L"), from));
}

// Continuing from the end of a run equals one longer run (the critical-speed steps rely on it).
TEST(WagonRunning, ContinuingARunEqualsOneLongerRun) {
  const auto P = empty();
  const FreightWagon w(P);
  auto whole = settings(P, 90, 3.0), first = settings(P, 90, 1.5);
  whole.y0 = first.y0 = {0.005, 0.0};
  const auto W = w.run(whole), F = w.run(first);
  auto second = settings(P, 90, 1.5);
  second.continue_from = &F;
  const auto S = w.run(second);
  // To the integration's error (rtol 1e-8; the continued run restarts CVODE at 1.5 s): 1e-6 of the
  // motions, 3e-6 of a stick-slip link's force, which the slider's switching times set.
  for (const char* c : {"ws_u_1", "body_y", "yaw"})
    EXPECT_NEAR(S.series(c).back(), W.series(c).back(), 1e-6 * (1 + std::abs(W.series(c).back()))) << c;
  EXPECT_NEAR(S.series("F_lat_3").back(), W.series("F_lat_3").back(), 3e-6 * (1 + std::abs(W.series("F_lat_3").back())));
  EXPECT_NEAR(S.series("s").back(), W.series("s").back(), 1e-9);
}

TEST(WagonRunning, SpeedProfileDistanceIsTheIntegralOfSpeed) {
  const SpeedProfile p{40.0, 20.0, 3.0, 2.0};
  double s = 0;
  const double dt = 1e-4;
  for (int i = 0; i < 200000; ++i) s += 0.5 * dt * (p.V(i * dt) + p.V((i + 1) * dt));
  EXPECT_NEAR(s, p.s(20.0), 1e-6);
  EXPECT_EQ(p.V(0.0), 40.0);
  EXPECT_EQ(p.V(19.0), 20.0);
}

TEST(WagonRunning, IrregularitiesAreSmoothSeededAndScaled) {
  Irregularity r;
  r.kind = IrregularityKind::random, r.amplitude = 0.0015, r.seed = 7;
  r.prepare(3000);
  double ss = 0;
  int n = 0;
  for (double s = 0; s < 3000; s += 0.5, ++n) ss += r.y(s) * r.y(s);
  EXPECT_NEAR(std::sqrt(ss / n), 0.0015, 0.0015 * 0.15);  // RMS of a finite stretch of a random process
  Irregularity r2 = r;
  r2.prepare(3000);
  EXPECT_EQ(r.y(1234.5), r2.y(1234.5));
  Irregularity r3 = r;
  r3.seed = 8;
  r3.prepare(3000);
  EXPECT_NE(r.y(1234.5), r3.y(1234.5));
  // The slope is the derivative of the alignment, for every kind.
  for (auto kind : {IrregularityKind::bump, IrregularityKind::sine, IrregularityKind::random}) {
    Irregularity q = r;
    q.kind = kind, q.amplitude = 0.005, q.wavelength = 25, q.start = 30;
    q.prepare(500);
    for (double s : {12.3, 35.0, 47.7, 101.1}) {
      const double h = 1e-5, fd = (q.y(s + h) - q.y(s - h)) / (2 * h);
      EXPECT_NEAR(q.dy(s), fd, 1e-6) << static_cast<int>(kind) << " at " << s;
    }
  }
}

TEST(WagonRunning, SummaryFindsAmplitudeAndFrequencyOfASine) {
  std::vector<double> x;
  for (int i = 0; i < 4000; ++i) x.push_back(0.002 * std::sin(2 * M_PI * 2.7 * i / 100.0) + 0.001);
  EXPECT_NEAR(amplitude(x, 0, x.size()), 0.002, 1e-6);
  EXPECT_NEAR(dominant_frequency(x, 100.0, 0.3, 10.0), 2.7, 0.01);
  EXPECT_EQ(dominant_frequency(std::vector<double>(100, 0.5), 100.0, 0.3, 10.0), 0.0);
}

// A run kicked at t = 0 (the leading wheelset 6 mm off centre) is assessed after its settling time:
// the start's Y/Q and sum Y, far above the running values, are not its maxima. The reference here:
// (Y/Q)_2m from the trace's own Y/Q column, brute-force 2 m windows every 0.5 m after the settling
// time and the nearest-rank 99.85 % (no 20 Hz low-pass; at 100 Hz it changes the 2 m means little).
TEST(WagonRunning, AKickedRunIsAssessedAfterItsSettlingTime) {
  const Parameters P = empty();
  const FreightWagon w(P);
  RunSettings rs = settings(P, 80, 10);
  rs.y0 = {0.006, 0.0};
  const WagonTrace tr = w.run(rs);
  const RunSummary S = summarise(tr, static_axle_load(w), 3e-4);
  const auto t = tr.series("t"), s = tr.series("s");
  double start_YQ = 0, start_sumY = 0;
  for (size_t i = 0; t[i] < 0.5; ++i)
    for (const char* wheel : {"1L", "1R"})
      start_YQ = std::max(start_YQ, tr.series(std::string("YQ_") + wheel)[i]), start_sumY = std::max(start_sumY, std::abs(tr.series("sumY_1")[i]));
  EXPECT_GT(start_YQ, 2 * S.YQ_2m_max) << "the kick's Y/Q is far above the assessed one";
  EXPECT_GT(start_sumY * 1e-3, 2 * S.sumY_2m_kN);
  EXPECT_EQ(S.settle_s, kSettleTime);
  EXPECT_NEAR(S.assessed_from_m, 80 / 3.6 * kSettleTime, 0.3);
  for (size_t k = 0; k < 4; ++k) {
    const char* wheel = std::array{"1L", "1R", "2L", "2R"}[k];
    const auto yq = tr.series(std::string("YQ_") + wheel);
    std::vector<double> means;
    const size_t i0 = static_cast<size_t>(std::find_if(t.begin(), t.end(), [](double v) { return v >= kSettleTime; }) - t.begin());
    for (double a = s[i0]; a + 2.0 <= s.back(); a += 0.5) {
      double sum = 0;
      int n = 0;
      for (size_t i = i0; i < s.size(); ++i)
        if (s[i] >= a && s[i] < a + 2.0) sum += yq[i], ++n;
      means.push_back(sum / n);
    }
    std::sort(means.begin(), means.end());
    const double ref = means[static_cast<size_t>(std::ceil(0.9985 * means.size())) - 1];
    EXPECT_NEAR(S.YQ_2m[k], ref, 0.03 * std::abs(ref) + 2e-3) << "wheel " << wheel;
  }
  EXPECT_TRUE(S.passed) << S.verdict;
  EXPECT_EQ(S.verdict.rfind("EN 14363: passed", 0), 0u) << S.verdict;
  // Each criterion says how near its limit it is, in per cent.
  const long share = std::lround(100 * S.YQ_2m_max / kYQLimit);
  EXPECT_NE(S.verdict.find("<= 0.8 (" + std::to_string(share) + " %)"), std::string::npos) << S.verdict;
  // No wheel lifts in this run; a wheel unloaded to Q = 0 for 0.5 s of the assessed section (the
  // trace's lift flags set by hand) is counted and fails the verdict, whatever the forces say.
  EXPECT_EQ(S.wheel_lift_s, 0.0);
  WagonTrace lifted = tr;
  const size_t col = static_cast<size_t>(std::find(tr.columns.begin(), tr.columns.end(), "lift_1R") - tr.columns.begin());
  ASSERT_LT(col, tr.columns.size());
  for (size_t i = 500; i < 550; ++i) lifted.rows[i][col] = 1.0;  // 5.0 to 5.5 s at 100 Hz
  const RunSummary L = summarise(lifted, static_axle_load(w), 3e-4);
  EXPECT_NEAR(L.wheel_lift_s, 0.5, 1e-12);
  EXPECT_EQ(L.wheel_lift_wheels, "1R");
  EXPECT_FALSE(L.passed);
  EXPECT_NE(L.verdict.find("wheel lift 0.5 s at 1R"), std::string::npos) << L.verdict;
  // Too short to assess: a clear error.
  EXPECT_THROW(summarise(tr, static_axle_load(w), 3e-4, 9.0), Error);
  // Sampled at 20 Hz the record has nothing above the standard's 20 Hz low-pass: assessed without it.
  rs.rate = 20;
  const RunSummary coarse = summarise(w.run(rs), static_axle_load(w), 3e-4);
  EXPECT_NEAR(coarse.YQ_2m_max, S.YQ_2m_max, 0.1 * S.YQ_2m_max);
}

// The loaded H2O set with the empty wagon's longitudinal links (400 kN/m, 3 kN: the bundled loaded
// sets before issue 49 gave them their own load law). Its centre is unstable from 77.6 km/h (a body
// sway at 1.8 Hz), which makes it the case of a small limit cycle that these tests need; the
// corrected H2O set does not hunt below 160 km/h.
Parameters h2o_with_soft_longitudinal_links() {
  io::ParamFile f = Parameters::read(test::source_dir() / "params/hbbills311-h2o.toml").file();
  for (auto [key, v] : {std::pair{"k", 400e3}, std::pair{"k1", 2.5e6}, std::pair{"T0", 3000.0}, std::pair{"c", 1000.0}})
    f.set("suspension.longitudinal", key, v);
  return Parameters::from(f);
}

// The loaded wagon's centre at 85 km/h is unstable: from 0.002 mm the motion grows (e-folding about
// 11 s) to a limit cycle of over a millimetre. A 30 s run cannot show it; continued until it
// settles, the run ends on the settled cycle, its time running on without a gap or a repeat.
TEST(WagonRunning, ARunContinuesUntilItsLimitCycleSettles) {
  const Parameters P = h2o_with_soft_longitudinal_links();
  const FreightWagon w(P);
  RunSettings rs = running_settings(P.values(), contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
  rs.speed = SpeedProfile::constant(85 / 3.6);
  rs.duration = 30;
  rs.y0 = {0.002e-3, 0.0};
  const double axle = static_axle_load(w);
  const RunSummary short_run = summarise(w.run(rs), axle, 3e-4);
  EXPECT_FALSE(short_run.cycle.settled) << short_run.cycle.text;
  EXPECT_GT(short_run.cycle.trend, 0.0);
  const WagonTrace tr = run_until_settled(w, rs, 300);
  const auto t = tr.series("t");
  EXPECT_GT(t.back(), 60.0);
  EXPECT_LT(t.back(), 300.0);
  for (size_t i = 1; i < t.size(); ++i) ASSERT_NEAR(t[i] - t[i - 1], 0.01, 1e-9) << "at " << t[i] << " s";
  const RunSummary S = summarise(tr, axle, 3e-4);
  EXPECT_TRUE(S.cycle.settled) << S.cycle.text;
  EXPECT_GT(S.cycle.amplitude, 0.5e-3) << S.cycle.text;
  EXPECT_NE(S.diagnostic.find("settled: "), std::string::npos) << S.diagnostic;
  EXPECT_THROW(run_until_settled(w, rs, 20), Error);  // shorter than the run itself
}

// The small-amplitude branch of a loaded set with soft longitudinal links (docs/running.md before
// issue 49): the centre is unstable above its linear critical speed (77.6 km/h); from 0.002 mm at 90 km/h the motion grows and settles on a
// 1.34 mm cycle at 1.88 Hz, on the tread, with the trailing wheelset's lateral links slipping
// part of each cycle: the links' dry friction bounds it. With the links held stuck (T0 = 2 MN)
// the same start grows to 4.87 mm, into flange contact, and fails EN 14363.
TEST(WagonRunning, TheLoadedCentresSmallBranchIsBoundedByTheLinksFriction) {
  auto settle = [](const Parameters& P, int* slipping_boxes) {
    const FreightWagon w(P);
    RunSettings rs = running_settings(P.values(), contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
    rs.speed = SpeedProfile::constant(90 / 3.6);
    rs.duration = 30;
    rs.rate = 50;
    rs.y0 = {0.002e-3, 0.0};
    const WagonTrace tr = run_until_settled(w, rs, 300);
    const auto t = tr.series("t");
    *slipping_boxes = 0;
    for (int b = 1; b <= 4; ++b) {
      const auto ph = tr.series("phase_lat_" + std::to_string(b));
      int slip = 0, n = 0;
      for (size_t i = 0; i < t.size(); ++i)
        if (t[i] > t.back() - 10) slip += ph[i] != 0, ++n;
      *slipping_boxes += slip > n / 5;  // slipping a fifth of the time or more
    }
    return summarise(tr, static_axle_load(w), 3e-4);
  };
  const Parameters P = h2o_with_soft_longitudinal_links();
  int slipping = 0;
  const RunSummary S = settle(P, &slipping);
  ASSERT_TRUE(S.cycle.settled) << S.cycle.text;
  EXPECT_NEAR(S.cycle.amplitude * 1e3, 1.34, 0.05) << S.cycle.text;
  EXPECT_NEAR(S.cycle.frequency_hz, 1.88, 0.03) << S.cycle.text;
  EXPECT_EQ(slipping, 2) << "the trailing wheelset's two lateral links slip";
  EXPECT_TRUE(S.passed) << S.verdict;
  io::ParamFile f = P.file();
  f.set("suspension.lateral", "T0", 2e6);
  f.set("suspension.longitudinal", "T0", 2e6);
  const RunSummary stuck = settle(Parameters::from(f), &slipping);
  ASSERT_TRUE(stuck.cycle.settled) << stuck.cycle.text;
  EXPECT_EQ(slipping, 0);
  EXPECT_NEAR(stuck.cycle.amplitude * 1e3, 4.87, 0.15) << stuck.cycle.text;
  EXPECT_FALSE(stuck.passed) << stuck.verdict;
}

// A constructed step diagram like the loaded set's after 15 s steps (2.17 / 0.34 / 0.89 mm at
// 100 / 90 / 80 km/h): the branch grows again as the speed falls, so the bracket is flagged; a
// branch that shrinks to its end is not.
TEST(WagonRunning, ANonMonotoneStepDiagramIsFlaggedNotBracketedSilently) {
  const CriticalSpeedSettings c;  // threshold 0.3 mm
  auto diagram = [&](std::vector<std::pair<double, double>> v_amp) {
    CriticalSpeedResult R;
    for (auto [v, a] : v_amp) R.steps.push_back({v, a, 0.0, 2.0, 0.0, a >= c.threshold * 1e3, false});
    bracket_steps(R, c);
    return R;
  };
  const auto bad = diagram({{110, 2.4}, {100, 2.17}, {90, 0.34}, {80, 0.89}, {70, 0.1}, {60, 0.0}});
  ASSERT_EQ(bad.non_monotone.size(), 1u);
  EXPECT_NE(bad.non_monotone[0].find("0.34 mm at 90 km/h -> 0.89 mm at 80 km/h"), std::string::npos) << bad.non_monotone[0];
  EXPECT_NE(bad.verdict.find("not monotone"), std::string::npos) << bad.verdict;
  ASSERT_TRUE(bad.bracket_kmh);
  EXPECT_EQ((*bad.bracket_kmh)[0], 70.0);
  // Dead at 90 km/h and hunting again at 80: flagged as such.
  const auto revived = diagram({{100, 1.5}, {90, 0.2}, {80, 0.9}, {70, 0.0}});
  ASSERT_FALSE(revived.non_monotone.empty());
  EXPECT_NE(revived.non_monotone[0].find("(hunting again)"), std::string::npos) << revived.non_monotone[0];
  // Growing as the speed falls from 140 km/h (towards a larger, flange-limited cycle) and then
  // shrinking to its end: one branch, not flagged.
  const auto rising = diagram({{140, 1.46}, {130, 2.42}, {120, 3.1}, {110, 3.82}, {100, 2.0}, {90, 0.1}, {80, 0.0}});
  EXPECT_TRUE(rising.non_monotone.empty()) << rising.verdict;
  // A rise over several steps, each under the factor (0.80 -> 0.96 -> 1.12 mm, 1.2 and 1.17 times)
  // but 1.4 times the smallest since the branch shrank: flagged once, from that smallest step.
  const auto gradual = diagram({{100, 4.3}, {90, 4.7}, {80, 0.80}, {70, 0.96}, {60, 1.12}, {50, 0.0}});
  ASSERT_EQ(gradual.non_monotone.size(), 1u) << gradual.verdict;
  EXPECT_NE(gradual.non_monotone[0].find("0.8 mm at 80 km/h -> 1.12 mm at 60 km/h"), std::string::npos) << gradual.non_monotone[0];
  // A step that did not settle within the longest step is named in the verdict.
  CriticalSpeedResult unsettled;
  for (auto [v, a] : std::vector<std::pair<double, double>>{{100, 1.2}, {90, 0.9}, {80, 0.05}}) {
    unsettled.steps.push_back({v, a, 0.0, 2.0, 0.0, a >= c.threshold * 1e3, false});
  }
  unsettled.steps[2].settled_from_above = false;
  bracket_steps(unsettled, c);
  EXPECT_NE(unsettled.verdict.find("did not settle within 120 s at 80 km/h"), std::string::npos) << unsettled.verdict;
  const auto good = diagram({{110, 1.3}, {100, 1.2}, {90, 1.0}, {80, 0.05}, {70, 0.0}});
  EXPECT_TRUE(good.non_monotone.empty()) << good.verdict;
  EXPECT_EQ(good.verdict, "the hunting branch dies out between 80.0 and 90.0 km/h");
}

}  // namespace
}  // namespace uicfit::wagon
