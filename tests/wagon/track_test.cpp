// The track's design alignment, its frame kinematics and its irregularities, against independent
// references: the centre line built in global coordinates by quadrature, finite differences, the
// spectra's closed-form integrals, and a measured file's own samples.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "common/error.hpp"
#include "common/format.hpp"
#include "io/track_file.hpp"
#include "test_util.hpp"
#include "wagon/track.hpp"

namespace uicfit::wagon {
namespace {

// A left curve of 400 m with 60 m clothoids from s = 100 m and 150 m of full curve, 100 mm cant.
Track curve_track() {
  Track T;
  T.design = Alignment::curve(100.0, 60.0, 150.0, 400.0, 0.1 / 1.5);
  return T;
}

// The centre line in global coordinates, X(s) = int cos(theta), Y(s) = int sin(theta) with the
// heading theta(s) = int kappa (both by Simpson's rule on a fine grid from s = 0), so that the
// frame's small-angle closed forms are checked against the exact geometry, not against themselves.
struct GlobalLine {
  const Alignment& a;
  double theta(double s) const {  // Simpson over [0, s]
    const int n = 2000;
    const double h = s / n;
    double sum = a.kappa(0) + a.kappa(s);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * a.kappa(i * h);
    return sum * h / 3;
  }
  std::array<double, 2> point(double s) const {
    const int n = 2000;
    const double h = s / n;
    std::array<double, 2> p{std::cos(theta(0)) + std::cos(theta(s)), std::sin(theta(0)) + std::sin(theta(s))};
    for (int i = 1; i < n; ++i) {
      const double w = i % 2 ? 4.0 : 2.0, th = theta(i * h);
      p[0] += w * std::cos(th), p[1] += w * std::sin(th);
    }
    return {p[0] * h / 3, p[1] * h / 3};
  }
};

// On the entry clothoid, the full curve and across the breakpoints, a wheelset 4.5 m ahead of or
// behind the frame's origin sees the centre line where the global geometry puts it (rotated into
// the frame): to 2e-6 m laterally (the small-angle terms at 9 m chords are 1e-7 m) and 1e-6 rad.
TEST(Track, FrameCentreLineMatchesTheGlobalGeometry) {
  const Track T = curve_track();
  const GlobalLine g{T.design};
  for (double s_ref : {95.0, 130.0, 158.0, 162.0, 230.0, 305.0, 340.0})
    for (double x : {4.5, -4.5}) {
      const auto o = g.point(s_ref), p = g.point(s_ref + x);
      const double th = g.theta(s_ref), dx = p[0] - o[0], dy = p[1] - o[1];
      const double lateral = -std::sin(th) * dx + std::cos(th) * dy;  // in the frame at s_ref
      EXPECT_NEAR(T.lateral(x, s_ref), lateral, 2e-6) << s_ref << " " << x;
      EXPECT_NEAR(T.heading(x, s_ref), g.theta(s_ref + x) - th, 1e-6) << s_ref << " " << x;
    }
  // A constant curve: the chord offset and heading of the closed form.
  Track C;
  C.design = Alignment(1 / 400.0, 0.0);
  EXPECT_NEAR(C.lateral(4.5, 123.0), 4.5 * 4.5 / 800.0, 1e-12);  // K2 differences at s = 123 m: rounding of 1e-14
  EXPECT_NEAR(C.heading(-4.5, 123.0), -4.5 / 400.0, 1e-14);
  EXPECT_NEAR(C.lateral_rate(4.5, 123.0), 0.0, 1e-15);
}

// The rates the equations use are the derivatives along the track of the positions (d/dt = V d/ds).
TEST(Track, RatesAreTheDerivativesAlongTheTrack) {
  Track T = curve_track();
  T.irregularity.kind = IrregularityKind::sine, T.irregularity.amplitude = 0.003, T.irregularity.wavelength = 25;
  T.cross_level.kind = IrregularityKind::sine, T.cross_level.amplitude = 0.002, T.cross_level.wavelength = 31;
  const double h = 1e-4;
  for (double s_ref : {90.0, 120.0, 200.0, 320.0})
    for (double x : {4.5, -4.5}) {
      EXPECT_NEAR(T.lateral_rate(x, s_ref), (T.lateral(x, s_ref + h) - T.lateral(x, s_ref - h)) / (2 * h), 1e-8) << s_ref;
      EXPECT_NEAR(T.roll_rate(x, s_ref), (T.roll(x, s_ref + h) - T.roll(x, s_ref - h)) / (2 * h), 1e-8) << s_ref;
    }
  // The design's pieces: kappa linear on the clothoid, its slope 1 / (R L), continuous at the ends.
  EXPECT_NEAR(T.design.dkappa(130.0), 1.0 / (400.0 * 60.0), 1e-15);
  EXPECT_NEAR(T.design.kappa(160.0 - 1e-9), 1 / 400.0, 1e-12);
  EXPECT_NEAR(T.design.cant(310.0 + 30.0), 0.05 / 1.5, 1e-12);
  EXPECT_EQ(T.design.kappa(500.0), 0.0);
  EXPECT_THROW(Alignment::curve(0.0, 0.0, 100.0, 400.0, 0.0), Error);
}

// The spectra's variance over 3 to 120 m against the closed-form integral of the alignment and
// vertical shape, A Omega_c^2 / (Omega_c^2 - Omega_r^2) [atan(Omega / Omega_r) / Omega_r -
// atan(Omega / Omega_c) / Omega_c]; a random vertical irregularity drawn at the spectrum's own
// level has that RMS; the high level is the low one times sqrt(A_high / A_low).
TEST(Track, SpectraHaveTheirClosedFormVariance) {
  using S = TrackSpectrum;
  const double lo = 2 * std::numbers::pi / 120.0, hi = 2 * std::numbers::pi / 3.0;
  auto F = [](double A, double O) {
    return A * S::Omega_c * S::Omega_c / (S::Omega_c * S::Omega_c - S::Omega_r * S::Omega_r) *
           (std::atan(O / S::Omega_r) / S::Omega_r - std::atan(O / S::Omega_c) / S::Omega_c);
  };
  const double va = F(S::A_a_low, hi) - F(S::A_a_low, lo), vv = F(S::A_v_high, hi) - F(S::A_v_high, lo);
  EXPECT_NEAR(S::rms(IrregularityChannel::alignment, TrackQuality::low), std::sqrt(va), 1e-9 * std::sqrt(va));
  EXPECT_NEAR(S::rms(IrregularityChannel::vertical, TrackQuality::high), std::sqrt(vv), 1e-9 * std::sqrt(vv));
  EXPECT_NEAR(S::rms(IrregularityChannel::alignment, TrackQuality::high) / S::rms(IrregularityChannel::alignment, TrackQuality::low),
              std::sqrt(S::A_a_high / S::A_a_low), 1e-12);
  std::printf("RMS over 3 to 120 m, low / high level: alignment %.3f / %.3f mm, vertical %.3f / %.3f mm, cross-level %.3f / %.3f mm\n",
              1e3 * S::rms(IrregularityChannel::alignment, TrackQuality::low), 1e3 * S::rms(IrregularityChannel::alignment, TrackQuality::high),
              1e3 * S::rms(IrregularityChannel::vertical, TrackQuality::low), 1e3 * S::rms(IrregularityChannel::vertical, TrackQuality::high),
              1e3 * S::rms(IrregularityChannel::cross_level, TrackQuality::low), 1e3 * S::rms(IrregularityChannel::cross_level, TrackQuality::high));
  Irregularity v(IrregularityChannel::vertical);
  v.kind = IrregularityKind::random, v.quality = TrackQuality::high, v.seed = 3;
  v.prepare(20000);
  EXPECT_NEAR(v.rms(), std::sqrt(vv), 0.01 * std::sqrt(vv));  // the midpoint harmonics' sum
  double ss = 0;
  int n = 0;
  for (double s = 0; s < 20000; s += 0.5, ++n) ss += v.y(s) * v.y(s);
  EXPECT_NEAR(std::sqrt(ss / n), std::sqrt(vv), 0.1 * std::sqrt(vv));  // a finite stretch of the process
}

std::filesystem::path write(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("uicfit-track-" + name);
  std::ofstream(p) << text;
  return p;
}

// A measured file: its samples come back at their positions (mm -> m), the slope between them is
// the interpolant's derivative, and bad rows are refused with their line and column.
TEST(Track, MeasuredGeometryIsReadAndInterpolated) {
  const auto p = write("good.csv", "# a test track\nchainage_m,alignment_mm,vertical_mm,cross_level_mm,gauge_mm\n"
                                   "0,0,0,0,0\n2.5,1.0,-2.0,0.5,0.3\n5,1.5,-1.0,0.0,0.1\n\n7.5,0.5,0.0,-0.5,0\n");
  const auto g = io::read_track_geometry(p);
  ASSERT_EQ(g.s.size(), 4u);
  EXPECT_EQ(g.gauge.size(), 4u);
  Irregularity a;
  a.set_samples(g.s, g.alignment);
  EXPECT_EQ(a.kind, IrregularityKind::measured);
  for (size_t i = 0; i < g.s.size(); ++i) EXPECT_NEAR(a.y(g.s[i]), g.alignment[i], 1e-15);
  EXPECT_NEAR(a.y(2.5), 1e-3, 1e-15);
  for (double s : {1.0, 3.3, 6.1}) EXPECT_NEAR(a.dy(s), (a.y(s + 1e-6) - a.y(s - 1e-6)) / 2e-6, 1e-7) << s;
  EXPECT_EQ(a.y(-10.0), 0.0);  // constant beyond the ends
  auto fails = [](const std::string& name, const std::string& text, const std::string& where) {
    try {
      io::read_track_geometry(write(name, text));
      ADD_FAILURE() << name << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
  };
  fails("header.csv", "s,alignment_mm\n0,1\n1,2\n", "header.csv:1:1: column 's': track geometry: the chainage column states no unit");
  fails("none.csv", "x,y\n0,1\n1,2\n", "none.csv: track geometry: no header line naming a chainage and an alignment column");
  fails("column.csv", "chainage_m,alignment_mm,vertical_mm,cross_level\n0,0,0,0\n1,0,0,0\n", "column.csv:1:4: column 'cross_level'");
  fails("number.csv", "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n0,0,0,0\n1,0,x,0\n", "number.csv:3:3: column 'vertical_mm'");
  fails("order.csv", "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n0,0,0,0\n0,0,0,0\n", "must increase");
  fails("width.csv", "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n0,0,0,0\n1,0,0\n", "short row");
}


// Track files as recording cars write them (issue 49): a German export (Latin-1, ';', decimal
// comma, a preamble, German names with units in brackets, the chainage in km) reads back to the
// plain file's samples; a chainage in km under a metre header (a file of 0.2 m) and millimetres
// under a metre header are refused with what they look like; a sidecar's [units] settles the
// first; a run outside the file is refused with both ranges.
TEST(Track, RecordingCarExportsAreReadOrRefusedWithTheirReason) {
  std::string plain = "chainage_m,alignment_mm,vertical_mm,cross_level_mm,gauge_mm\n";
  std::string german = "Messwagen RAILab;Strecke 1733\r\nExport vom 03.11.2026\r\nKm [km];Richtung [mm];H\xF6he [mm];\xDC" "berh\xF6hung [mm];Spurweite [mm]\r\n";
  auto dot = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", v);
    return std::string(b);
  };
  auto comma = [&](double v) {
    std::string s = dot(v);
    for (auto& c : s)
      if (c == '.') c = ',';
    return s;
  };
  for (int i = 0; i <= 400; ++i) {
    const double s = 12300 + 0.5 * i, a = 2 * std::sin(i / 9.0), z = -1.5 * std::cos(i / 13.0), h = 0.75 * std::sin(i / 5.0), g = 0.25;
    plain += dot(s) + "," + dot(a) + "," + dot(z) + "," + dot(h) + "," + dot(g) + "\n";
    german += comma(s / 1000) + ";" + comma(a) + ";" + comma(z) + ";" + comma(h) + ";" + comma(g) + "\r\n";
  }
  const std::string clean = plain;
  const auto P = io::read_track_geometry(write("plain.csv", clean));
  const auto G = io::read_track_geometry(write("export.csv", german));
  ASSERT_EQ(G.s.size(), P.s.size());
  for (size_t i = 0; i < P.s.size(); ++i) {
    ASSERT_NEAR(G.s[i], P.s[i], 1e-6) << i;  // km -> m
    EXPECT_NEAR(G.alignment[i], P.alignment[i], 1e-9);
    EXPECT_NEAR(G.vertical[i], P.vertical[i], 1e-9);
    EXPECT_NEAR(G.cross_level[i], P.cross_level[i], 1e-9);
    EXPECT_NEAR(G.gauge[i], P.gauge[i], 1e-9);
  }
  std::string notes;
  for (const auto& n : G.notes) notes += n + "\n";
  EXPECT_NE(notes.find("chainage: column 1 'Km [km]' in km"), std::string::npos) << notes;
  EXPECT_NE(notes.find("cross_level: column 4 '\xC3\x9C" "berh\xC3\xB6hung [mm]' in mm"), std::string::npos) << notes;
  // The run must lie inside the file: 12 300 to 12 500 m.
  EXPECT_NO_THROW(io::check_track_covers(G, "export.csv", 12310, 12490));
  try {
    io::check_track_covers(G, "export.csv", 15, 136);
    ADD_FAILURE() << "a run outside the file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the run covers s = 15 to 136 m (both wheelsets), the file " + num::plain(12300) + " to " + num::plain(12500) + " m"),
              std::string::npos)
        << e.what();
  }
  // The kilometres under a metre header: 0.5 mm between rows, a file of 0.2 m.
  std::string km = "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n";
  for (int i = 0; i <= 400; ++i) km += dot(12.3 + 0.0005 * i) + ",1,0,0\n";
  try {
    io::read_track_geometry(write("km.csv", km));
    ADD_FAILURE() << "km under a metre header was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the rows are 0.5 mm apart (median)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the chainage reads as kilometres, state its unit as km"), std::string::npos) << e.what();
  }
  // ... settled by the sidecar's [units].
  const auto km_path = write("km-side.csv", km);
  std::ofstream(std::filesystem::path(km_path).replace_extension(".toml")) << "[units]\nchainage = \"km\"\n";
  const auto K = io::read_track_geometry(km_path);
  EXPECT_NEAR(K.s.front(), 12300.0, 1e-6);
  EXPECT_NEAR(K.s.back(), 12500.0, 1e-6);
  // A unit row with a unit the track reader does not take: refused by its name, with the column.
  std::string inch = "Station;Richtung;H\xF6he;\xDC" "berh\xF6hung\nkm;inch;mm;mm\n";
  for (int i = 0; i <= 400; ++i) inch += comma(0.0005 * i) + ";1,0;0;0\n";
  try {
    io::read_track_geometry(write("inch.csv", inch));
    ADD_FAILURE() << "an alignment in inches was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("column 'Richtung': track geometry: 'inch' is not a unit of the alignment (expected mm | m)"), std::string::npos)
        << e.what();
  }
  // A rig recording given as a track file, with its sidecar beside it: named as what it is.
  try {
    io::read_track_geometry(test::source_dir() / "measurements/lat-empty-decay-01.csv");
    ADD_FAILURE() << "a rig recording was read as a track file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("it is a rig record's, and lat-empty-decay-01.csv a rig recording, not a track file"), std::string::npos)
        << e.what();
  }
  // Millimetres under a metre header: a 2 m alignment.
  try {
    io::read_track_geometry(write("mm.csv", "chainage_m,alignment_m,vertical_m,cross_level_m\n0,2,0,0\n0.5,1.5,0,0\n1,0,0,0\n"));
    ADD_FAILURE() << "millimetres under a metre header were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the alignment reaches " + num::plain(2000) + " mm, more than 0.1 m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace uicfit::wagon
