#pragma once
// A finished (or partly finished) study on disk: results.csv (one row a sample: inputs, outputs,
// status), summary.json (per output mean, sd, 5/50/95 % quantiles and rank correlations with
// every input; failures; the probability of hunting below the service speed), and the page
// with a histogram and ECDF per output and scatter plots of the strongest input-output pairs.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "study/study.hpp"

namespace uicfit::report {

struct StudyPage {
  std::filesystem::path page;
  nlohmann::json summary;
};

StudyPage write_study_results(const study::Study& s, const std::filesystem::path& out);

}  // namespace uicfit::report
