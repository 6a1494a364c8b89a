// uicfit wagon: the full wagon simulator (standstill runs; running in running.cpp).
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "common/param_spec.hpp"
#include "io/text_file.hpp"
#include "wagon/freight_wagon.hpp"

namespace uicfit::cli {

namespace {
struct WagonOptions {
  std::string params, out, direction = "lateral", locks;
  std::optional<double> freight_mass, freight_density;
  double displacement = 0.05, duration = 10.0, rate = 200.0, hold = 0.5, rtol = 1e-8;
};

wagon::Parameters load(const WagonOptions& o) {
  auto P = wagon::Parameters::read(o.params);
  if (o.freight_mass) P.values().freight_mass = *o.freight_mass;
  if (o.freight_density) P.values().freight_density = *o.freight_density;
  warn_if_inconsistent(P, o.params);
  return P;
}

int run_inertia(const WagonOptions& o) {
  const auto P = load(o);
  const auto I = wagon::loaded_inertia(P.values(), P.values().freight_mass, P.values().freight_density);
  std::cout << nlohmann::json{{"mass", I.mass}, {"com", I.com}, {"I_roll", I.I_roll}, {"I_pitch", I.I_pitch},
                              {"I_yaw", I.I_yaw}, {"freight_height", I.freight_height}}
                   .dump(2)
            << "\n";
  return kExitOk;
}

int run_static(const WagonOptions& o) {
  const auto P = load(o);
  const wagon::FreightWagon w(P);
  const auto S = w.static_equilibrium();
  nlohmann::json boxes = nlohmann::json::array();
  const char* names[4] = {"front left", "front right", "rear left", "rear right"};
  for (int i = 0; i < 4; ++i)
    boxes.push_back({{"box", names[i]}, {"deflection_m", S.deflection[i]}, {"box_load_N", S.box_load[i]},
                     {"wheel_load_N", S.wheel_load[i]}});
  std::cout << nlohmann::json{{"body_z_m", S.z}, {"roll_rad", S.roll}, {"pitch_rad", S.pitch}, {"boxes", boxes},
                              {"sprung_mass_kg", w.body().inertia().mass},
                              {"total_mass_kg", w.body().inertia().mass + 2 * P.values().wheelset_mass}}
                   .dump(2)
            << "\n";
  return kExitOk;
}

wagon::BodyDof dof_named(const std::string& n) {
  static const std::pair<const char*, wagon::BodyDof> m[] = {{"x", wagon::kX}, {"y", wagon::kY}, {"z", wagon::kZ},
                                                             {"roll", wagon::kRoll}, {"pitch", wagon::kPitch}, {"yaw", wagon::kYaw}};
  for (auto [k, v] : m)
    if (n == k) return v;
  throw Error("--lock: unknown coordinate '" + n + "': expected x | y | z | roll | pitch | yaw");
}

int run_rig(const WagonOptions& o) {
  wagon::FreightWagon w(load(o));
  std::stringstream ls(o.locks);
  for (std::string item; std::getline(ls, item, ',');)
    if (!item.empty()) w.lock(dof_named(item));
  solve::CvodeOptions co;
  co.rtol = o.rtol;
  co.atol = 1e-3 * o.rtol * std::max(std::abs(o.displacement), 1e-3);
  co.stiff = true;
  std::cerr << "uicfit wagon rig: " << o.direction << " pull-out " << o.displacement * 1e3 << " mm, hold " << o.hold
            << " s, " << o.duration << " s after release ...\n";
  const auto tr = w.rig(o.direction == "lateral" ? wagon::RigDirection::lateral : wagon::RigDirection::longitudinal,
                        o.displacement, o.duration, o.rate, o.hold, co);
  io::write_file_atomic(o.out, tr.csv());
  std::cerr << "uicfit wagon rig: " << tr.rows.size() << " samples, " << tr.events << " stick/slip and stop events, wrote "
            << o.out << "\n";
  return kExitOk;
}

void common_options(CLI::App* s, WagonOptions& o) {
  s->add_option("--params", o.params, "wagon parameter set (TOML), e.g. params/hbbills311-empty.toml")
      ->required()
      ->check(CLI::ExistingFile);
  s->add_option("--freight-mass", o.freight_mass, "override the freight mass [kg]");
  s->add_option("--freight-density", o.freight_density, "override the freight density [kg/m^3]");
}
}  // namespace

void add_wagon(CLI::App& app, Action& run) {
  auto* wg = app.add_subcommand("wagon", "The full wagon simulator (car body, wheelsets, suspension, stops)");
  wg->require_subcommand(1);
  auto o = std::make_shared<WagonOptions>();
  auto* in = wg->add_subcommand("inertia", "Mass [kg], centre of mass [m], inertias [kg m^2] and freight height [m], as JSON");
  common_options(in, *o);
  in->callback([o, &run] { run = [o] { return run_inertia(*o); }; });
  auto* st = wg->add_subcommand("static", "Static equilibrium: spring deflections [m], box and wheel loads [N], the sprung mass (body and freight) and\nthe total mass (with both wheelsets) [kg], as JSON");
  common_options(st, *o);
  st->callback([o, &run] { run = [o] { return run_static(*o); }; });
  auto* rg = wg->add_subcommand(
      "rig",
      "The rig test on the whole wagon: the car body displaced laterally or longitudinally, held with\n"
      "every link slider in its pull-out state, then released; wheelsets held on the track. Writes\n"
      "body coordinates [m, rad], per box the relative displacements [m], link forces [N], vertical\n"
      "load [N] and link phases (0 stick, 1 slip+, -1 slip-).");
  common_options(rg, *o);
  rg->add_option("--direction", o->direction, "lateral | longitudinal")->check(CLI::IsMember({"lateral", "longitudinal"}));
  rg->add_option("--displacement", o->displacement, "pull-out displacement of the car body [m]");
  rg->add_option("--duration", o->duration, "simulated time after release [s]");
  rg->add_option("--rate", o->rate, "output sample rate [Hz]");
  rg->add_option("--hold", o->hold, "held time before release [s]");
  rg->add_option("--rtol", o->rtol, "CVODE relative tolerance [-]");
  rg->add_option("--lock", o->locks, "car body coordinates held fixed, comma separated (x,y,z,roll,pitch,yaw)");
  rg->add_option("--out", o->out, "output CSV")->required();
  rg->callback([o, &run] { run = [o] { return run_rig(*o); }; });
  add_wagon_running(wg, run);
}

}  // namespace uicfit::cli
