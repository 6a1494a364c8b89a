#pragma once
// Where a design's expected link comes from (uicfit design --link): a fit's JSON (its element,
// values, rig mass and noise), a wagon parameter set's link (lateral or longitudinal, at the set's
// static box load for a load-dependent link), or values typed as name=value in SI.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "design/design.hpp"
#include "friction/element.hpp"

namespace uicfit::design {

struct ExpectedLink {
  Element element;
  std::vector<double> values;  // SI, element.specs() order
  std::string source;
  std::optional<double> mass;            // kg, a fit's first record's rig mass
  std::optional<double> noise_x, noise_F;  // m (a decay fit's noise), N (a forced fit's)
  std::optional<double> load;              // N, where the values hold: a fit's records' (geometric mean), a law's N_ref, a set's box load
  std::optional<std::vector<double>> exponents;  // a load law's (k, k1, T0, c)
  double residual_over_noise = 0;  // a fit's residual RMS / noise (0: not a fit)
};

// "k=310000,k1=2.2e6,T0=3400,c=1100" for `element`: Error naming a missing, unknown or
// out-of-range parameter.
ExpectedLink link_from_values(const std::string& text, const Element& element);
ExpectedLink link_from_fit(const std::filesystem::path& fit_json);  // a fit's or a load law's JSON
ExpectedLink link_from_set(const std::filesystem::path& set_toml, const std::string& direction);
// A path ending in .json or .toml is read as a file, anything else as values.
ExpectedLink read_expected_link(const std::string& text, const Element& element, const std::string& direction);

// A design as the CLI and Python ask for it: the options as typed (units at the edge: mm, N, Hz,
// s), one place that turns them into a Setup and runs it.
struct Request {
  std::string link, element = "coulomb", direction = "lateral", target;
  std::vector<std::string> decays, forced;        // "48@8", "25@0.5@6"
  std::vector<double> loop_amplitudes_mm{1, 2, 5, 10, 20};
  double mass = 0, noise_mm = 0, force_noise = 0;  // 0: from the fit, when --link is one
  double rate = 200, hold = 0.5;
  int max_tests = 4;
  bool fit_drift = true;
  // A load law's plan (candidates with a load): where the link holds (kN; 0: from the link), the
  // expected exponents ("k1=0.867,c=0.996"; default the law's, else 1), all four exponents fitted.
  double link_load_kn = 0;
  std::string exponents;
  bool free_exponents = false;
};
Design run_request(const Request& r);

}  // namespace uicfit::design
