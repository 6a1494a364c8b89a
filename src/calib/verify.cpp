#include "calib/verify.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/fit.hpp"
#include "fit/forced_input.hpp"
#include "fit/signal.hpp"
#include "io/measurement.hpp"
#include "io/text_file.hpp"
#include "report/gnuplot.hpp"
#include "wagon/freight_wagon.hpp"

namespace uicfit::calib {
namespace fs = std::filesystem;

namespace {
// Linear interpolation of (t, y) on a uniform grid starting at t0 with step h.
double interp(const std::vector<double>& y, double t0, double h, double t) {
  const double u = (t - t0) / h;
  if (u <= 0) return y.front();
  const auto i = static_cast<size_t>(u);
  if (i + 1 >= y.size()) return y.back();
  const double a = u - static_cast<double>(i);
  return (1 - a) * y[i] + a * y[i + 1];
}

// The fit that finds a record's nuisances (offsets, release, drift) with the physics of the
// parameter set held fixed, in the set's element.
fit::FitOptions held_set_options(const wagon::LinkSet& L) {
  fit::FitOptions fo;
  fo.fix = {{"k", L.main.k}, {"k1", L.main.k1}, {"T0", L.main.T0}, {"c", L.main.c}};
  if (!L.extra_branches.empty()) {
    // The branches in the element's labels' order (radius T0 / k1 increasing): the same link.
    std::vector<std::pair<double, double>> br{{L.main.k1, L.main.T0}};
    br.insert(br.end(), L.extra_branches.begin(), L.extra_branches.end());
    std::stable_sort(br.begin(), br.end(), [](const auto& a, const auto& b) { return a.second / a.first < b.second / b.first; });
    fo.element = "sliders:" + std::to_string(br.size());
    fo.fix["k1"] = br[0].first, fo.fix["T0"] = br[0].second;
    for (size_t i = 1; i < br.size(); ++i) {
      fo.fix["k1_" + std::to_string(i + 1)] = br[i].first;
      fo.fix["T0_" + std::to_string(i + 1)] = br[i].second;
    }
  } else if (L.breakaway > 1) {
    fo.element = "two-level";
    fo.fix.erase("T0");
    fo.fix["T0k"] = L.main.T0, fo.fix["T0s"] = L.breakaway * L.main.T0;
  } else if (std::isfinite(L.x_p)) {
    fo.element = "progressive";
    fo.fix["x_p"] = L.x_p;
  } else if (L.spread > 0) {
    fo.element = "iwan";
    fo.fix["spread"] = L.spread;
  } else if (L.gap > 0) {
    fo.element = "clearance";
    fo.fix["gap"] = L.gap;
  }
  fo.starts = 1;
  return fo;
}

// A decay re-simulated on the whole wagon on the rig, released from the record's x0 at its
// release time: the wagon's box-1 displacement and link force on the record's samples.
void wagon_decay(const wagon::Parameters& P, const Measurement& m, const fit::FitResult& nf, const VerifyOptions& opt, VerifyResult& R,
                 fit::FitSeries& s) {
  const bool lateral = m.direction == Direction::lateral;
  const double x0 = nf.nuisance.at(0).get("x0"), off = nf.nuisance.at(0).get("offset"), t_rel = nf.nuisance.at(0).get("release_time");
  const double drift = nf.nuisance.at(0).get("drift");
  wagon::FreightWagon w(P);
  if (!opt.free_rotations) w.lock(wagon::kRoll), w.lock(wagon::kPitch), w.lock(wagon::kYaw);
  solve::CvodeOptions co;
  co.rtol = 1e-9, co.atol = 1e-12, co.stiff = true;
  const double rate = 4 * m.sample_rate, duration = m.t.back() - t_rel;
  const auto tr = w.rig(lateral ? wagon::RigDirection::lateral : wagon::RigDirection::longitudinal, x0, duration, rate, 0.0, co);
  R.events = tr.events;
  std::vector<double> d, F;
  const size_t cd = lateral ? 7 : 8, cF = lateral ? 9 : 10;  // box 1: d_lat, d_long, F_lat, F_long
  for (const auto& row : tr.rows) d.push_back(row[cd]), F.push_back(row[cF]);
  for (size_t i = 0; i < m.t.size(); ++i) {
    const double tau = m.t[i] - t_rel;
    const double xw = interp(d, 0.0, 1.0 / rate, tau);
    s.x_elem_fit[i] = xw;
    s.x_fit[i] = off + drift * tau + xw;
    s.F_fit[i] = tau < 0 ? s.F_fit[i] : interp(F, 0.0, 1.0 / rate, tau);
    s.residual[i] = m.x[i] - s.x_fit[i];
  }
  const auto af = fit::savitzky_golay_split(s.x_fit, s.release_index, s.sg_half, s.sg_order, 2, 1.0 / m.sample_rate);
  for (size_t i = 0; i < af.size(); ++i) s.F_fit_filtered[i] = -m.mass * af[i];
  const auto vf = fit::savitzky_golay(s.x_elem_fit, 3, 2, 1, 1.0 / m.sample_rate);
  for (size_t i = 0; i < vf.size(); ++i) s.v_fit[i] = m.t[i] < t_rel ? 0.0 : vf[i];
}

// A forced test: the wagon's link element at box 1, driven along the measured (smoothed)
// displacement at the box's static load.
void wagon_forced(const wagon::Parameters& P, const Measurement& m, const fit::FitResult& nf, fit::FitSeries& s) {
  const bool lateral = m.direction == Direction::lateral;
  wagon::FreightWagon w(P);
  const auto S = w.static_equilibrium();
  wagon::LinkElement el = lateral ? w.suspension().boxes[0].lateral : w.suspension().boxes[0].longitudinal;
  const fit::ForcedInput in = fit::prepare_forced(m);
  const double N = S.box_load[0], F_off = nf.nuisance.at(0).get("force_offset");
  // The recording starts mid-cycle: every branch starts at the fraction of its limit that the
  // nuisance estimate found (f_init = phi T0), not at a pull-out from rest.
  const double phi = nf.nuisance.at(0).get("f_init_fraction");
  el.start_at(in.x[0], phi, N);
  for (size_t i = 0; i < m.t.size(); ++i) {
    el.follow(in.x[i], N);
    s.F_fit[i] = el.force(in.x[i], in.v[i], N) + F_off;
    s.residual[i] = m.force[i] - s.F_fit[i];
  }
}
}  // namespace

VerifyResult verify_rig(const fs::path& params, const fs::path& mpath, const VerifyOptions& opt) {
  const wagon::Parameters P = wagon::Parameters::read(params);
  const Measurement m = read_measurement(mpath);
  const auto& v = P.values();
  const double quarter = (v.body_mass + v.freight_mass) / 4;
  if (std::abs(m.mass - quarter) > 0.05 * quarter)
    throw Error(Location{m.toml_path.string()}, "load state mismatch: the rig mass " + num::with_unit(m.mass, "kg") +
                                                    " is not a quarter of the wagon's body and freight (" +
                                                    num::with_unit(quarter, "kg") + ", " + params.string() + ")");
  const bool lateral = m.direction == Direction::lateral;
  const fit::FitResult nf = fit::fit_tests({m}, held_set_options(lateral ? v.lateral : v.longitudinal));
  VerifyResult R;
  R.params = params.string();
  R.test = m.name;
  R.kind = to_string(m.kind);
  R.direction = to_string(m.direction);
  R.data_unit = nf.data_unit;
  fit::FitSeries s = fit::evaluate_fit(nf, 0, m);  // measured side, element coordinates
  s.draw_trajectory = nullptr;  // the bands are noise-only around the wagon's trajectory
  if (m.kind == TestKind::decay) wagon_decay(P, m, nf, opt, R, s);
  else wagon_forced(P, m, nf, s);
  R.noise_sigma = nf.noise_sigma;
  double ss = 0;
  for (double r : s.residual) ss += r * r;
  R.residual_rms = std::sqrt(ss / static_cast<double>(s.residual.size()));
  R.consistent = R.residual_rms <= 1.5 * R.noise_sigma;
  R.verdict = m.name + ": residual RMS / noise = " + num::ratio(R.residual_rms / R.noise_sigma) + " (at most 1.5 is consistent): " +
              (R.consistent ? "consistent, the wagon with this parameter set reproduces the rig test"
                            : "INCONSISTENT, the wagon with this parameter set does not reproduce the rig test");
  R.series = s;
  R.loops = report::compare_test(s);
  return R;
}

fs::path write_verify_report(const VerifyResult& r, const fs::path& dir) {
  fs::create_directories(dir);
  std::ostringstream body;
  body << "<p><a href=\"../index.html\">&larr; index</a></p><h1>Verification: " << report::html_escape(r.test) << "</h1>\n"
       << "<p>parameter set <code>" << report::html_escape(r.params) << "</code>, " << r.kind << " test, " << r.direction
       << ", re-simulated on the whole wagon (" << r.events << " stick/slip and stop events).</p>\n<p class="
       << (r.consistent ? "ok" : "bad") << ">" << report::html_escape(r.verdict) << "</p>\n"
       << "<h2>Loops, measured against the wagon</h2>\n" << report::metrics_html(r.loops);
  const auto& s = r.series;
  report::Figure th{r.test + "-verify", r.test + ": measured against the whole-wagon simulation", {}, 960, 600};
  report::Panel p{"", "time [s]", r.data_unit == "m" ? "displacement [mm]" : "force [kN]", "", {}, false, 2.0};
  report::Series meas{"measured", s.t, {}, {}, "points pt 7 ps 0.25", 0}, wag{"wagon", s.t, {}, {}, "lines lw 1.5", 1};
  report::Panel rp{"residual", "time [s]", r.data_unit == "m" ? "residual [µm]" : "residual [N]", "", {}, false, 1.0};
  report::Series rs{"residual", s.t, {}, {}, "lines lw 0.8", 2};
  for (size_t i = 0; i < s.t.size(); ++i) {
    if (r.data_unit == "m") meas.y.push_back(s.x_meas[i] * 1e3), wag.y.push_back(s.x_fit[i] * 1e3), rs.y.push_back(s.residual[i] * 1e6);
    else meas.y.push_back(s.F_meas[i] * 1e-3), wag.y.push_back(s.F_fit[i] * 1e-3), rs.y.push_back(s.residual[i]);
  }
  p.series = {meas, wag};
  rp.series = {rs};
  th.panels = {p, rp};
  const auto fig = report::render(th, dir);
  if (fig.ok)
    body << "<figure><img src=\"" << fig.svg.filename().string() << "\"><figcaption>measured against the wagon (<a href=\""
         << fig.png.filename().string() << "\">PNG</a>)</figcaption></figure>\n";
  else body << "<p class=bad>Figure not made: " << report::html_escape(fig.error) << "</p>\n";
  const report::FigureRef loop = report::loop_figure(s, dir, &r.loops);
  body << report::figure_html(loop, dir);
  io::write_file_atomic(dir / "index.html", report::html_page("uicfit verification: " + r.test, body.str()));
  nlohmann::json j = {{"page_title", "Verification on the wagon: " + r.test + " with " + fs::path(r.params).filename().string() +
                                         (r.consistent ? " (consistent)" : " (INCONSISTENT)")},
                      {"params", r.params}, {"test", r.test}, {"residual_rms", r.residual_rms}, {"noise_sigma", r.noise_sigma},
                      {"consistent", r.consistent}, {"verdict", r.verdict}, {"loops", report::to_json(r.loops)}};
  io::write_file_atomic(dir / "summary.json", j.dump(2) + "\n");
  return dir / "index.html";
}

}  // namespace uicfit::calib
