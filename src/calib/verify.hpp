#pragma once
// Verification of a parameter set against a rig recording on the whole wagon.
//
// Decay test: the nuisance values of the recording (release displacement, sensor offset,
// release time, drift) are estimated with the set's link parameters held fixed; the whole wagon
// is then pulled out by that displacement and released (wheelsets held; by default the body
// rotations locked as on the rig, whose body only translates), and the axle-box displacement is
// compared with the recording. Forced test: the wagon's axle-box link element is driven along
// the measured displacement (the motion is prescribed, so the wagon's dynamics do not enter).
// Verdict: consistent when the residual RMS is within 1.5 x the noise level.
#include <filesystem>
#include <string>
#include <vector>

#include "fit/model_eval.hpp"
#include "report/fit_report.hpp"

namespace uicfit::calib {

struct VerifyOptions {
  bool free_rotations = false;  // let roll, pitch and yaw of the body move
};

struct VerifyResult {
  std::string params, test, kind, direction;
  double residual_rms = 0, noise_sigma = 0;  // data unit
  std::string data_unit;
  bool consistent = false;
  std::string verdict;
  fit::FitSeries series;  // x_fit / F_fit: the wagon's response
  report::TestComparison loops;
  long events = 0;
};

VerifyResult verify_rig(const std::filesystem::path& params, const std::filesystem::path& measurement,
                        const VerifyOptions& opt = {});

// reports/<dir>/index.html and summary.json (linked from the reports index).
std::filesystem::path write_verify_report(const VerifyResult& r, const std::filesystem::path& dir);

}  // namespace uicfit::calib
