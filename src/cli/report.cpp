// uicfit compare / report: loops and figures of fits, HTML pages.
#include <iostream>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "fit/model_eval.hpp"
#include "fit/result_read.hpp"
#include "fit/load_law.hpp"
#include "report/fit_report.hpp"
#include "report/law_report.hpp"

namespace uicfit::cli {

namespace {
struct CompareOptions {
  std::string fit, out;
  bool json = false;
  report::BandOptions band;
};
struct ReportOptions {
  std::vector<std::string> fits;
  std::string out = "reports";
};

int run_compare(const CompareOptions& o) {
  const fit::FitResult r = fit::read_fit(o.fit);
  std::vector<std::string> notes;
  const auto ms = report::load_fit_measurements(r, std::filesystem::path(o.fit).parent_path(), notes);
  for (const auto& n : notes) std::cerr << "uicfit: warning: " << n << "\n";
  const std::filesystem::path dir = o.out.empty() ? std::filesystem::path("reports") / r.name / "figures" : std::filesystem::path(o.out);
  nlohmann::json all = nlohmann::json::array();
  int rc = kExitOk;
  for (size_t i = 0; i < ms.size(); ++i) {
    const auto s = fit::evaluate_fit(r, i, ms[i]);
    std::cerr << "[" << i + 1 << "/" << ms.size() << "] " << s.test << ": " << o.band.realisations << " noise realisations\n";
    const auto c = report::compare_test(s, o.band);
    auto j = report::to_json(c);
    nlohmann::json figs = nlohmann::json::array();
    for (const auto& f : report::test_figures(s, dir, &c)) {
      figs.push_back({{"caption", f.caption}, {"svg", f.files.ok ? f.files.svg.string() : ""},
                      {"png", f.files.ok ? f.files.png.string() : ""}, {"error", f.files.error}});
      if (!f.files.ok) {
        std::cerr << "uicfit: error: figure not made: " << f.files.error << "\n";
        rc = kExitFailed;
      }
    }
    j["figures"] = figs;
    if (o.json) all.push_back(j);
    else std::cout << report::format_table(c);
  }
  if (o.json) std::cout << all.dump(2) << "\n";
  else std::cout << "figures in " << dir.string() << "\n";
  return rc;
}

int run_report(const ReportOptions& o) {
  int rc = kExitOk;
  for (size_t i = 0; i < o.fits.size(); ++i) {
    std::cerr << "[" << i + 1 << "/" << o.fits.size() << "] report " << o.fits[i] << "\n";
    try {
      const auto page = fit::is_load_law_file(o.fits[i]) ? report::write_law_report(fit::read_load_law(o.fits[i]), o.fits[i], o.out)
                                                         : report::write_fit_report(fit::read_fit(o.fits[i]), o.fits[i], o.out);
      std::cout << page.string() << "\n";
    } catch (const Error& e) {
      std::cerr << "uicfit: error: " << e.what() << "\n";
      rc = kExitFailed;
    }
  }
  report::write_index(o.out);
  std::cout << (std::filesystem::path(o.out) / "index.html").string() << "\n";
  return rc;
}
}  // namespace

void add_report(CLI::App& app, Action& run) {
  auto c = std::make_shared<CompareOptions>();
  auto* cmp = app.add_subcommand("compare",
                                 "Compare fitted and measured tests of a fit, with what noise alone would do. Metrics per test:\n"
                                 "loop metrics (dissipated energy [J], peak force [N], stick and slip stiffness [N/m], breakout\n"
                                 "force [N], equivalent viscous damping [N s/m]) and, for decays, displacement metrics without a\n"
                                 "derivative (half-cycle amplitudes [m], drop over the first slipping half cycle [m], slip and stick\n"
                                 "frequency [Hz], time [s] and amplitude [m] of the last slip, centre and amplitude [m] of the\n"
                                 "final oscillation). Each gets a noise band (2.5-97.5 % over noise realisations of the fitted\n"
                                 "test through the same pipeline) and a verdict; the test an overall verdict. Figures: SVG, PNG.\n"
                                 "Exit status 0 also when a test is not consistent (the verdict is output, not an error).");
  cmp->add_option("fit", c->fit, "fit JSON written by 'uicfit fit'")->required()->check(CLI::ExistingFile);
  cmp->add_option("--out", c->out, "folder for the figures [default: reports/<name>/figures]");
  cmp->add_flag("--json", c->json, "print JSON instead of the table");
  cmp->add_option("--realisations", c->band.realisations, "noise realisations per test (0: no bands)")
      ->default_val(200)
      ->check(CLI::Range(0, 100000));
  cmp->add_option("--seed", c->band.seed, "seed of the noise realisations")->default_val(c->band.seed);
  cmp->callback([c, &run] { run = [c] { return run_compare(*c); }; });

  auto r = std::make_shared<ReportOptions>();
  auto* rep = app.add_subcommand("report",
                                 "Write an HTML report per fit (parameters with uncertainty, identifiability, diagnostics,\n"
                                 "loop metrics, figures, provenance with SHA-256) and the index of all reports.");
  rep->add_option("fits", r->fits, "fit JSON files")->required();
  rep->add_option("--out", r->out, "reports folder [default: reports]");
  rep->callback([r, &run] { run = [r] { return run_report(*r); }; });
}

}  // namespace uicfit::cli
