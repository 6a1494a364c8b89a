// Simulates a rig decay with the exact solver, writes it as a recording, fits it, and prints
// the fitted link against the truth: the library used from outside, through its public headers.
#include <uicfit/fit/fit.hpp>
#include <uicfit/friction/rig.hpp>
#include <uicfit/io/measurement.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::filesystem::path dir = argv[1];
  const uicfit::LinkParams<double> truth{2.0e5, 1.5e6, 2000.0, 800.0};
  const auto times = uicfit::uniform_times(6.0, 200.0);
  const auto tr = uicfit::simulate_decay_exact(uicfit::pulled_out_setup(3391.0, truth, 0.05), times);
  std::ofstream csv(dir / "sim.csv");
  csv << "t,x\n";
  for (size_t i = 0; i < times.size(); ++i) csv << times[i] << "," << tr.x[i] + 1e-5 * std::sin(37.0 * i) << "\n";
  csv.close();
  std::ofstream(dir / "sim.toml") << "[test]\nname = \"sim\"\nkind = \"decay\"\ndirection = \"lateral\"\n\n[rig]\nmass = 3391.0\n\n"
                                     "[channels]\ntime = \"t\"\ndisplacement = \"x\"\n\n[units]\ntime = \"s\"\ndisplacement = \"m\"\n";
  const auto r = uicfit::fit::fit_tests({uicfit::read_measurement(dir / "sim.csv")}, {});
  const double want[4] = {truth.k, truth.k1, truth.T0, truth.c};
  int bad = !r.converged;
  for (int i = 0; i < 4; ++i) {
    std::printf("%s %.6g (truth %.6g)\n", r.params[i].name.c_str(), r.params[i].value, want[i]);
    bad += std::abs(r.params[i].value / want[i] - 1) > 0.02;
  }
  return bad == 0 ? 0 : 1;
}
