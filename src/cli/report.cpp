// uicfit compare / diff / report: loops and figures of fits, two fits of one link, HTML pages.
#include <iostream>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/fit_diff.hpp"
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

struct DiffOptions {
  std::string a, b;
  bool json = false;
};

// Exit 1 when a parameter differs beyond the reported errors.
int run_diff(const DiffOptions& o) {
  const fit::FitResult a = fit::read_fit(o.a), b = fit::read_fit(o.b);
  const auto diffs = fit::diff_fits(a, b);
  bool differs = false;
  nlohmann::json j = nlohmann::json::array();
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  std::cout << a.name << " (" << a.interval << " errors) against " << b.name << " (" << b.interval << " errors), element " << a.element << ":\n";
  for (const auto& d : diffs) {
    differs = differs || d.verdict.rfind("differs", 0) == 0;
    j.push_back({{"parameter", d.name}, {"unit", d.unit}, {"a", d.a}, {"b", d.b}, {"se_a", opt(d.se_a)}, {"se_b", opt(d.se_b)},
                 {"z_reported", opt(d.z_reported)}, {"z_wald", opt(d.z_wald)}, {"verdict", d.verdict}});
    if (o.json) continue;
    std::cout << "  " << d.name << ": " << num::pm(d.a, d.se_a.value_or(NAN), d.unit) << " -> " << num::pm(d.b, d.se_b.value_or(NAN), d.unit);
    if (d.z_reported) std::cout << "  z = " << num::plain(*d.z_reported, 3) << " (white-noise errors: " << num::plain(d.z_wald.value_or(NAN), 3) << ")";
    std::cout << "  " << d.verdict << "\n";
  }
  if (o.json) std::cout << j.dump(2) << "\n";
  return differs ? kExitFailed : kExitOk;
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

  auto d = std::make_shared<DiffOptions>();
  auto* df = app.add_subcommand("diff",
                                "Two fits of one link (same element and direction) parameter by parameter: both values with the\n"
                                "errors each fit reports (Newey-West where its residuals are correlated), z = (b - a) / sqrt(se_a^2 +\n"
                                "se_b^2), and z with the white-noise errors alone. |z| <= 2 is the same link within what the\n"
                                "records tell; a difference beyond the white-noise errors only is the element's model error.\n"
                                "Exit status 1 when a parameter differs beyond the reported errors.");
  df->add_option("a", d->a, "first fit JSON")->required()->check(CLI::ExistingFile);
  df->add_option("b", d->b, "second fit JSON")->required()->check(CLI::ExistingFile);
  df->add_flag("--json", d->json, "print JSON instead of the table");
  df->callback([d, &run] { run = [d] { return run_diff(*d); }; });

  auto r = std::make_shared<ReportOptions>();
  auto* rep = app.add_subcommand("report",
                                 "Write an HTML report per fit (parameters with uncertainty, identifiability, diagnostics,\n"
                                 "loop metrics, figures, provenance with SHA-256) and the index of all reports.");
  rep->add_option("fits", r->fits, "fit JSON files")->required();
  rep->add_option("--out", r->out, "reports folder [default: reports]");
  rep->callback([r, &run] { run = [r] { return run_report(*r); }; });
}

}  // namespace uicfit::cli
