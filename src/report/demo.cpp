#include "report/demo.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "friction/rig.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "report/gnuplot.hpp"

namespace uicfit::report {
namespace fs = std::filesystem;

fs::path write_dry_friction_demo(const RigDecaySetup<double>& su, double duration, double rate, const fs::path& dir) {
  const RigTrace tr = simulate_decay_exact(su, uniform_times(duration, rate));
  RigDecaySolution<double> sol(su, duration);
  const auto& last = sol.pieces().back();
  std::vector<FigureRef> figs;
  {
    Figure f{"fig8-2-time", "Time series of the displacement (cf. seed fig. 8.2)", {}, 900, 500};
    Panel p{"", "time [s]", "displacement [m]", "", {{"x", tr.t, tr.x, {}, "lines lw 1.2", 0}}};
    f.panels = {p};
    figs.push_back({"Linear decay envelope while the slider slips, then harmonic motion once it sticks.", render(f, dir)});
  }
  {
    Figure f{"fig8-3-loop", "Hysteresis loop of the restoring force (cf. seed fig. 8.3)", {}, 900, 560};
    Panel p{"", "displacement [m]", "restoring force F = k x + f [N]", "", {{"F", tr.x, tr.F, {}, "lines lw 1", 0}}};
    f.panels = {p};
    figs.push_back({"The complete loop: slopes k + k1 while sticking, k while slipping.", render(f, dir)});
  }
  {
    std::vector<double> xs, Fs;
    for (size_t i = 0; i < tr.t.size(); ++i)
      if (tr.t[i] >= value_of(last.t0)) xs.push_back(tr.x[i]), Fs.push_back(tr.F[i]);
    Figure f{"fig8-4-zoom", "Zoomed view of the hysteresis loop (cf. seed fig. 8.4)", {}, 900, 560};
    Panel p{"final oscillation centre x_e = " + std::to_string(last.xe) + " m, not 0", "displacement [m]",
            "restoring force [N]", "", {{"F (final stick)", xs, Fs, {}, "lines lw 1.5", 1},
                                        {"origin", {0.0, 0.0}, {*std::min_element(Fs.begin(), Fs.end()), *std::max_element(Fs.begin(), Fs.end())}, {}, "lines dt 2", 6}}};
    f.panels = {p};
    figs.push_back({"The final harmonic motion is not centred on the true origin: the slider moved.", render(f, dir)});
  }
  {
    Figure f{"fig8-5-trace3d", "Slider force against displacement and velocity (cf. seed fig. 8.5)", {}, 900, 700};
    Panel p{"", "velocity [m/s]", "displacement [m]", "slider force [N]", {{"(v, x, f)", tr.v, tr.x, tr.f, "lines lw 1", 0}}, true};
    f.panels = {p};
    figs.push_back({"The slider force plateaus at ±T0 while slipping (Coulomb law in the f-v projection).", render(f, dir)});
  }
  std::ostringstream body;
  body << "<p><a href=\"../index.html\">&larr; index</a></p><h1>Dry-friction element: the seed's chapter 8 demonstration</h1>"
       << "<p>m = " << su.m << " kg, k = " << su.link.k << " N/m, k1 = " << su.link.k1 << " N/m, T0 = " << su.link.T0
       << " N, c = " << su.link.c << " N s/m, released at x0 = " << su.x0 << " m; exact event-driven solution, "
       << sol.pieces().size() - 1 << " stick/slip events, stuck for good at t = " << value_of(last.t0) << " s.</p>\n";
  for (const auto& f : figs) {
    if (!f.files.ok) body << "<p class=bad>Figure not made: " << html_escape(f.files.error) << "</p>\n";
    else
      body << "<figure><img src=\"" << f.files.svg.filename().string() << "\"><figcaption>" << html_escape(f.caption)
           << " (<a href=\"" << f.files.png.filename().string() << "\">PNG</a>)</figcaption></figure>\n";
  }
  io::write_file_atomic(dir / "index.html", html_page("uicfit: dry-friction demonstration", body.str()));
  io::write_file_atomic(dir / "summary.json", nlohmann::json{{"page_title", "Dry-friction element: seed chapter 8 demonstration"}}.dump() + "\n");
  return dir / "index.html";
}

}  // namespace uicfit::report
