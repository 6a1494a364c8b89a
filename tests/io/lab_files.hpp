#pragma once
// One decay record, written as labs write it: the same samples in every dialect and format the
// reader takes. The samples are integers of a fine tick (0.1 ms, 0.01 um, 0.1 N), so each
// dialect prints exactly the same decimal digits in its own unit and decimal mark, and a plain
// CSV of the record is the reference every other file must read back to.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "friction/rig.hpp"
#include "friction/rig_exact.hpp"
#include "test_util.hpp"

namespace uicfit::test {

struct LabRecord {
  std::vector<int64_t> t;  // 0.1 ms ticks
  std::vector<int64_t> x;  // 0.01 um ticks (1e-8 m)
  std::vector<int64_t> F;  // 0.1 N ticks
  double mass = 3391.0;    // kg
};

// A lateral decay of a known link (the bundled records' neighbourhood): pulled out to 45 mm,
// held 0.5 s, released; 200 Hz for 9 s; sensor zero 3 mm, noise 30 um; the link's force as a
// load cell sees it (k x + f + c v, 150 N zero, 20 N noise).
inline LabRecord make_lab_record(unsigned seed = 7, double rate = 200.0, double duration = 9.0) {
  const LinkParams<double> L{2.08e5, 1.55e6, 2050.0, 850.0};
  LabRecord r;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nx(0.0, 30e-6), nF(0.0, 20.0);
  const auto times = uniform_times(duration, rate);
  const double t_rel = 0.5013;
  RigDecaySolution<double> sol(pulled_out_setup(r.mass, L, 0.045), duration);
  const UicLink<double> el{L};
  for (double t : times) {
    double x, v, f;
    sol.eval(t - t_rel, x, v, f);
    r.t.push_back(std::llround(t * 1e4));
    r.x.push_back(std::llround((x + 3e-3 + nx(rng)) * 1e8));
    r.F.push_back(std::llround((el.force(x, v, f) + 150.0 + nF(rng)) * 10.0));
  }
  return r;
}

// v / 10^frac with exactly `frac` digits after the decimal mark `dec`.
inline std::string decimal(int64_t v, int frac, char dec = '.') {
  const bool neg = v < 0;
  std::string d = std::to_string(neg ? -v : v);
  if (frac > 0) {
    if (static_cast<int>(d.size()) <= frac) d.insert(0, static_cast<size_t>(frac + 1) - d.size(), '0');
    d.insert(d.size() - static_cast<size_t>(frac), 1, dec);
  } else {
    d.append(static_cast<size_t>(-frac), '0');
  }
  return (neg ? "-" : "") + d;
}

// The channels in a unit: ticks * 10^-frac of the printed unit.
struct Printed {
  int t_frac, x_frac, F_frac;  // digits after the mark: t in its unit, x, F
};
inline Printed ms_mm_kN() { return {1, 5, 4}; }  // 0.1 ms, 1e-5 mm, 1e-4 kN
inline Printed s_m_N() { return {4, 8, 1}; }
inline Printed s_um_N() { return {4, 2, 1}; }
inline Printed s_mm_kN() { return {4, 5, 4}; }

inline std::string row(const LabRecord& r, size_t i, Printed p, char sep, char dec, bool force = true) {
  std::string s = decimal(r.t[i], p.t_frac, dec) + sep + decimal(r.x[i], p.x_frac, dec);
  if (force) s += sep + decimal(r.F[i], p.F_frac, dec);
  return s;
}

// Latin-1 bytes of a UTF-8 text whose characters are all below U+0100.
inline std::string to_latin1(const std::string& u) {
  std::string o;
  for (size_t i = 0; i < u.size(); ++i) {
    const auto b = static_cast<unsigned char>(u[i]);
    if (b < 0x80) o.push_back(u[i]);
    else o.push_back(static_cast<char>(((b & 0x1F) << 6) | (static_cast<unsigned char>(u[++i]) & 0x3F)));
  }
  return o;
}

}  // namespace uicfit::test
