#pragma once
// Per-fit report: figures, loop metrics measured against fitted, and an HTML page with the
// parameters, uncertainty, identifiability, diagnostics and provenance; plus the index over all
// report pages in a folder.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fit/model_eval.hpp"
#include "fit/result.hpp"
#include "report/compare.hpp"
#include "report/gnuplot.hpp"
#include "report/loops.hpp"

namespace uicfit::report {

struct FigureRef {
  std::string caption;
  FigureFiles files;
};
// The loop figure shows the comparison's noise envelope when one is given.
std::vector<FigureRef> test_figures(const fit::FitSeries& s, const std::filesystem::path& dir,
                                    const TestComparison* c = nullptr);

// A figure on a page (SVG, with a link to its PNG), relative to the page's folder.
std::string figure_html(const FigureRef& f, const std::filesystem::path& page_dir);
// The hysteresis loop alone (fit and verify pages).
FigureRef loop_figure(const fit::FitSeries& s, const std::filesystem::path& dir, const TestComparison* c = nullptr);

// Re-reads the fit's measurements (paths as recorded, else relative to `fit_dir`'s parent),
// checks their SHA-256 against the fit, and returns them with a note per changed file.
std::vector<Measurement> load_fit_measurements(const fit::FitResult& r, const std::filesystem::path& fit_dir,
                                               std::vector<std::string>& notes);

// Writes DIR/<name>/index.html (+ figures, summary.json); returns the page path.
std::filesystem::path write_fit_report(const fit::FitResult& r, const std::filesystem::path& fit_json,
                                       const std::filesystem::path& reports_dir);
// DIR/index.html: one row per fit page found under DIR (from each page's summary.json with a
// "fit"), a link to every other page whose summary.json has a "page_title", and the extra pages
// (title, relative link) given.
void write_index(const std::filesystem::path& reports_dir,
                 const std::vector<std::pair<std::string, std::string>>& extra_pages = {});

std::string html_escape(const std::string& s);
// The comparison's verdict and table (id "compare-<test>"), for the fit and verify pages.
std::string metrics_html(const TestComparison& c);
// A number for a page: num::plain with PREC significant digits, an en dash for NaN or infinity.
std::string html_number(double v, int prec = 4);
std::string html_page(const std::string& title, const std::string& body);

}  // namespace uicfit::report
