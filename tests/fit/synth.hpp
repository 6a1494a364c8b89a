#pragma once
// Synthetic rig recordings written in the acquisition format (CSV in mm and ms + TOML), from
// the exact rig model with seeded noise, a sensor offset, a slow drift and a held segment.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "friction/rig.hpp"
#include "test_util.hpp"

namespace uicfit::test {

struct SynthCase {
  std::string name;
  double m;
  LinkParams<double> link;
  double x0;               // m
  double noise = 50e-6;    // m (decay) or N (forced)
  double offset = 3e-3;    // m
  double drift = 0.0;      // m/s
  double hold = 0.5;       // s held before release (release at t = hold + 0.0013)
  double rate = 200.0;     // Hz
  double duration = 9.0;   // s
  bool lateral = true;
  bool si_units = false;   // CSV in s and m instead of ms and mm
  double cubic_force = 0;  // N, forced: an elastic error cubic_force (x / amp)^3 that no element has (no work per cycle)
};

inline std::filesystem::path write_decay(const std::filesystem::path& dir, const SynthCase& c, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, c.noise);
  const double t_rel = c.hold + 0.0013;
  const auto times = uniform_times(c.duration, c.rate);
  std::vector<double> tau(times.size());
  for (size_t i = 0; i < times.size(); ++i) tau[i] = times[i] - t_rel;
  RigDecaySolution<double> sol(pulled_out_setup(c.m, c.link, c.x0), c.duration);
  std::string csv = "t,x\n";
  char buf[96];
  for (size_t i = 0; i < times.size(); ++i) {
    double x, v, f;
    sol.eval(tau[i], x, v, f);
    const double meas = x + c.offset + c.drift * tau[i] + n(rng);
    if (c.si_units) std::snprintf(buf, sizeof buf, "%.7f,%.8f\n", times[i], meas);
    else std::snprintf(buf, sizeof buf, "%.4f,%.5f\n", times[i] * 1e3, meas * 1e3);  // ms, mm
    csv += buf;
  }
  const auto stem = dir / c.name;
  write(stem.string() + ".csv", csv);
  write(stem.string() + ".toml", "[test]\nname = \"" + c.name + "\"\nkind = \"decay\"\ndirection = \"" +
                                     (c.lateral ? "lateral" : "longitudinal") + "\"\n\n[rig]\nmass = " +
                                     std::to_string(c.m) +
                                     "\n\n[channels]\ntime = \"t\"\ndisplacement = \"x\"\n\n[units]\ntime = \"" +
                                     (c.si_units ? "s" : "ms") + "\"\ndisplacement = \"" + (c.si_units ? "m" : "mm") + "\"\n");
  return stem.string() + ".csv";
}

// Forced: x = A sin(2 pi f t) + slow second harmonic, force in kN with noise, ';' delimiter.
inline std::filesystem::path write_forced(const std::filesystem::path& dir, const SynthCase& c, double amp,
                                          double freq, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nF(0.0, c.noise), nx(0.0, 5e-6);
  const auto times = uniform_times(c.duration, c.rate);
  std::vector<double> x(times.size()), v(times.size());
  const double w = 2 * std::numbers::pi * freq;
  for (size_t i = 0; i < times.size(); ++i) {
    x[i] = amp * std::sin(w * times[i]) + 0.2 * amp * std::sin(0.5 * w * times[i]);
    v[i] = amp * w * std::cos(w * times[i]) + 0.1 * amp * w * std::cos(0.5 * w * times[i]);
  }
  const RigTrace tr = simulate_forced(c.link, times, x, v, 0.0);
  std::string csv = "time;disp;force\n";
  char buf[128];
  for (size_t i = 0; i < times.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.4f;%.6f;%.6f\n", times[i], (x[i] + nx(rng)) * 1e3, (tr.F[i] + c.cubic_force * std::pow(x[i] / amp, 3) + 150.0 + nF(rng)) * 1e-3);
    csv += buf;
  }
  const auto stem = dir / c.name;
  write(stem.string() + ".csv", csv);
  write(stem.string() + ".toml", "[test]\nname = \"" + c.name +
                                     "\"\nkind = \"forced\"\ndirection = \"lateral\"\n\n[rig]\nmass = " +
                                     std::to_string(c.m) +
                                     "\n\n[channels]\ntime = \"time\"\ndisplacement = \"disp\"\nforce = \"force\"\n\n"
                                     "[units]\ntime = \"s\"\ndisplacement = \"mm\"\nforce = \"kN\"\n\n[format]\n"
                                     "delimiter = \";\"\n");
  return stem.string() + ".csv";
}

}  // namespace uicfit::test
