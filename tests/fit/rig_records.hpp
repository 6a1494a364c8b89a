#pragma once
// Decay records as acquisition systems write them, from the plain element (so that a right
// answer exists): long tails after the decay, any rate, short or missing holds, sensor offset
// and drift, a recorder step, dropped rows, outlier bursts and a sensor range that clips.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "friction/rig.hpp"
#include "test_util.hpp"

namespace uicfit::test {

struct RigRecord {
  std::string name;
  double m = 3391;               // kg
  LinkParams<double> link{2.2e5, 1.8e6, 2000, 800};
  double x0 = 0.05;              // m, pull-out
  double noise = 30e-6;          // m
  double offset = 0, drift = 0;  // m, m/s
  double hold = 0.5;             // s
  double rate = 200;             // Hz
  double duration = 10;          // s
  double quantum = 0;            // m, recorder step (0: none)
  double missing = 0;            // fraction of rows dropped at random
  int outliers = 0;              // outlier bursts
  int burst = 1;                 // samples per burst
  double outlier_size = 2.5e-3;  // m
  double clip = 0;               // m, sensor range |x| <= clip (0: none), measured coordinates
};

inline std::filesystem::path write_rig_record(const std::filesystem::path& dir, const RigRecord& c, unsigned seed,
                                              std::vector<double>* outlier_times = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, c.noise);
  std::uniform_real_distribution<double> u(0, 1);
  const double t_rel = c.hold + 0.37 / c.rate;
  const auto times = uniform_times(c.duration, c.rate);
  RigDecaySolution<double> sol(pulled_out_setup(c.m, c.link, c.x0), c.duration);
  std::vector<double> x(times.size());
  for (size_t i = 0; i < times.size(); ++i) {
    double xe, v, f;
    sol.eval(times[i] - t_rel, xe, v, f);
    x[i] = xe + c.offset + c.drift * (times[i] - t_rel) + n(rng);
  }
  for (int k = 0; k < c.outliers; ++k) {
    const size_t at = static_cast<size_t>(u(rng) * static_cast<double>(x.size() - c.burst));
    const double sign = u(rng) < 0.5 ? -1 : 1;
    for (int j = 0; j < c.burst; ++j) x[at + j] += sign * c.outlier_size;
    if (outlier_times) outlier_times->push_back(times[at]);
  }
  std::string csv = "t,x\n";
  char buf[96];
  for (size_t i = 0; i < x.size(); ++i) {
    if (c.missing > 0 && i > 0 && u(rng) < c.missing) continue;
    double v = x[i];
    if (c.clip > 0) v = std::clamp(v, -c.clip, c.clip);
    if (c.quantum > 0) v = c.quantum * std::round(v / c.quantum);
    std::snprintf(buf, sizeof buf, "%.6f,%.6f\n", times[i], v * 1e3);  // s, mm
    csv += buf;
  }
  return write_decay_recording(dir, c.name, c.m, csv);
}

}  // namespace uicfit::test
