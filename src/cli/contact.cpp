// uicfit contact table: wheelset-rail contact geometry and equivalent conicity.
#include <cstdio>
#include <iostream>

#include "cli/common.hpp"
#include "common/param_spec.hpp"
#include "contact/geometry.hpp"
#include "io/text_file.hpp"
#include "report/gnuplot.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::cli {

namespace {
struct ContactOptions {
  std::string params, out, wheel_csv, rail_csv;
  double y_max = 0.012, step = 0.0001;
};

int run_table(const ContactOptions& o) {
  const auto sch = wagon::wagon_schema();
  const auto f = io::read_param_file(o.params, sch);
  contact::TrackSettings s{f.get_or_default(sch, "contact", "gauge"), f.get_or_default(sch, "contact", "flange_back"),
                           f.get_or_default(sch, "contact", "cant"), f.get_or_default(sch, "contact", "r0")};
  std::shared_ptr<const contact::Profile> wheel = std::make_shared<contact::S1002Wheel>();
  std::shared_ptr<const contact::Profile> rail = std::make_shared<contact::Uic60Rail>();
  if (!o.wheel_csv.empty()) wheel = std::make_shared<contact::TableProfile>(contact::TableProfile::read(o.wheel_csv));
  if (!o.rail_csv.empty()) rail = std::make_shared<contact::TableProfile>(contact::TableProfile::read(o.rail_csv));
  std::cerr << "contact geometry of " << wheel->name() << " on " << rail->name() << ", |y| <= " << o.y_max * 1e3 << " mm ...\n";
  const contact::ContactGeometry g(wheel, rail, s);
  std::string csv = "y,roll,yc_right,yc_left,r_right,r_left,angle_right,angle_left,A_right,B_right,A_left,B_left\n";
  report::Series roll{"roll [mrad]", {}, {}, {}, "lines lw 2", 0}, dr{"dr = r(right) - r(left) [mm]", {}, {}, {}, "lines lw 2", 1};
  report::Series ycr{"right wheel", {}, {}, {}, "lines lw 2", 2}, ycl{"left wheel", {}, {}, {}, "lines lw 2", 3};
  for (const auto& c : g.table(o.y_max, o.step)) {
    csv += format_double(c.y) + "," + format_double(c.roll);
    for (auto f : {&contact::PointGeometry::yc, &contact::PointGeometry::r, &contact::PointGeometry::angle})
      csv += "," + format_double(c.right.p[0].*f) + "," + format_double(c.left.p[0].*f);
    for (const auto* w : {&c.right, &c.left}) csv += "," + format_double(w->p[0].A) + "," + format_double(w->p[0].B);
    csv += "\n";
    const double y = c.y * 1e3;
    roll.x.push_back(y), roll.y.push_back(c.roll * 1e3);
    dr.x.push_back(y), dr.y.push_back((c.right.p[0].r - c.left.p[0].r) * 1e3);
    // Contact positions on each rail, from its gauge point (positive towards the field side).
    ycr.x.push_back(y), ycr.y.push_back(c.right.p[0].yc * 1e3 - 0.5e3 * s.gauge);
    ycl.x.push_back(y), ycl.y.push_back(-c.left.p[0].yc * 1e3 - 0.5e3 * s.gauge);
  }
  io::write_file_atomic(o.out, csv);
  std::cout << "equivalent conicity (harmonic linearisation):\n  amplitude [mm]   tan(gamma_e) [-]\n";
  for (double A : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0}) std::printf("  %6.1f           %.4f\n", A, g.equivalent_conicity(A * 1e-3));
  std::cout << "table: " << o.out << " (SI: m, rad)\n";
  const report::Panel p1{"wheelset roll and rolling-radius difference", "", "roll [mrad], dr [mm]", "", {roll, dr}};
  const report::Panel p2{"contact points on the rails", "lateral wheelset displacement y [mm] (+ towards the right rail)",
                         "from the gauge point [mm] (+ field side)", "", {ycr, ycl}};
  const auto out = std::filesystem::path(o.out);
  const auto fig = report::render({out.stem().string() + "-geometry", "Contact geometry: " + wheel->name() + " on " + rail->name(),
                                   {p1, p2}, 960, 800},
                                  out.parent_path().empty() ? std::filesystem::path(".") : out.parent_path());
  if (fig.ok) std::cout << "figure: " << fig.png.string() << "\n";
  else std::cerr << "figure not made: " << fig.error << "\n";
  return kExitOk;
}
}  // namespace

void add_contact(CLI::App& app, Action& run) {
  auto* ct = app.add_subcommand("contact", "Wheel-rail contact geometry");
  ct->require_subcommand(1);
  auto o = std::make_shared<ContactOptions>();
  auto* tb = ct->add_subcommand("table",
                                "Contact geometry of a rigid wheelset against its lateral displacement y [m]: roll [rad],\n"
                                "contact positions [m], rolling radii [m], contact angles [rad], Hertz relative\n"
                                "curvatures A, B [1/m]; and the equivalent\n"
                                "conicity [-] against amplitude [mm]; a figure (PNG, SVG) of roll, rolling-radius difference and\n"
                                "contact positions against y beside the CSV. Profiles: S1002 and UIC60 built in, or CSV (y_mm,z_mm).");
  tb->add_option("--params", o->params, "parameter set with a [contact] section")->required()->check(CLI::ExistingFile);
  tb->add_option("--out", o->out, "output CSV")->required();
  tb->add_option("--y-max", o->y_max, "largest lateral displacement [m]");
  tb->add_option("--step", o->step, "step of y [m]");
  tb->add_option("--wheel-csv", o->wheel_csv, "wheel profile CSV (y_mm, z_mm; closed-form S1002 convention)");
  tb->add_option("--rail-csv", o->rail_csv, "rail profile CSV (y_mm, z_mm; uncanted, crown at 0, z down)");
  tb->callback([o, &run] { run = [o] { return run_table(*o); }; });
}

}  // namespace uicfit::cli
