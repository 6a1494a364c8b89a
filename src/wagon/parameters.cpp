#include "wagon/parameters.hpp"

namespace uicfit::wagon {

io::ParamSchema wagon_schema() {
  io::ParamSchema s;
  s.sections = {
      {"carbody", "car body (seed tables 7.1 and 7.3)", kCarBodySpecs, true},
      {"geometry", "suspension geometry", kGeometrySpecs, true},
      {"freight", "freight loading (seed ch. 7)", kFreightSpecs, false},
      {"wheelset", "each of the two wheelsets", kWheelsetSpecs, true},
      {"suspension.vertical", "vertical spring at each axle box", kVerticalSpecs, true, kVerticalChoices},
      {"suspension.lateral", "UIC link element, lateral, at each axle box (an axle box's own section below overrides it key by key)", kLinkLoadSpecs, true, kLinkChoices},
      {"suspension.longitudinal", "UIC link element(s), longitudinal, at each axle box (an axle box's own section below overrides it key by key)", kLinkLoadSpecs, true, kLinkChoices},
      {"suspension.lateral.1L", "the lateral link at axle box 1L (wheelset 1, left)", kLinkLoadSpecs, false, kLinkChoices, "suspension.lateral"},
      {"suspension.lateral.1R", "the lateral link at axle box 1R (wheelset 1, right)", kLinkLoadSpecs, false, kLinkChoices, "suspension.lateral"},
      {"suspension.lateral.2L", "the lateral link at axle box 2L (wheelset 2, left)", kLinkLoadSpecs, false, kLinkChoices, "suspension.lateral"},
      {"suspension.lateral.2R", "the lateral link at axle box 2R (wheelset 2, right)", kLinkLoadSpecs, false, kLinkChoices, "suspension.lateral"},
      {"suspension.longitudinal.1L", "the longitudinal link at axle box 1L", kLinkLoadSpecs, false, kLinkChoices, "suspension.longitudinal"},
      {"suspension.longitudinal.1R", "the longitudinal link at axle box 1R", kLinkLoadSpecs, false, kLinkChoices, "suspension.longitudinal"},
      {"suspension.longitudinal.2L", "the longitudinal link at axle box 2L", kLinkLoadSpecs, false, kLinkChoices, "suspension.longitudinal"},
      {"suspension.longitudinal.2R", "the longitudinal link at axle box 2R", kLinkLoadSpecs, false, kLinkChoices, "suspension.longitudinal"},
      {"impact", "axle-guard stops", kImpactSpecs, false},
      {"contact", "wheel-rail contact (S1002 wheels on UIC60 rails)", kContactSpecs, false, kContactChoices},
  };
  s.meta_keys = {"description", "source", "created", "uicfit_version", "git_commit", "base", "fits", "notes"};
  s.allow_sources = true;
  return s;
}

io::ParamSchema contact_schema() {
  io::ParamSchema s = wagon_schema();
  for (auto& sec : s.sections) sec.required = sec.path == "contact";
  return s;
}

namespace {
LinkSet link_set(const io::ParamFile& f, const io::ParamSchema& s, const std::string& sec) {
  auto get = [&](const char* n) { return f.get_or_default(s, sec, n); };
  LinkSet L;
  L.main = {get("k"), get("k1"), get("T0"), get("c")};
  for (auto [k1, T0] : {std::pair{"k1_2", "T0_2"}, std::pair{"k1_3", "T0_3"}, std::pair{"k1_4", "T0_4"}})
    if (get(T0) > 0) L.extra_branches.push_back({get(k1), get(T0)});
  if (const double T0s = get("T0s"); T0s > 0) {
    if (T0s < L.main.T0) throw Error("[" + sec + "] T0s = " + std::to_string(T0s) + " N is below T0 = " + std::to_string(L.main.T0) +
                                     " N: the static breakout must be at least the kinetic limit");
    L.breakaway = T0s / L.main.T0;
  }
  if (const double xp = get("x_p"); xp > 0) L.x_p = xp;
  L.spread = get("spread");
  L.gap = get("gap");
  // An element named in the file (regen writes it) must be what the section holds.
  const io::SectionSpec* spec = s.section(sec);
  const std::string named = spec && !spec->falls_back_to.empty() && !(f.choices.count(sec) && f.choices.at(sec).count("element")) ? spec->falls_back_to : sec;
  if (const auto c = f.choices.find(named); c != f.choices.end() && c->second.count("element")) {
    const std::string& e = c->second.at("element");
    const size_t want = e.rfind("sliders:", 0) == 0 ? static_cast<size_t>(e.back() - '1') : 0;
    const bool two = get("T0s") > 0, prog = get("x_p") > 0, iw = L.spread > 0, play = L.gap > 0;
    if (L.extra_branches.size() != want || two != (e == "two-level") || prog != (e == "progressive") || (iw && e != "iwan") ||
        (play && e != "clearance"))
      throw Error("[" + sec + "] element = \"" + e + "\" does not match the section: " + std::to_string(L.extra_branches.size()) +
                  " further branch(es) with T0_i > 0 (" + std::to_string(want) + " expected), T0s " + (two ? "set" : "0") + ", x_p " +
                  (prog ? "set" : "0") + ", spread " + (iw ? "set" : "0") + ", gap " + (play ? "set" : "0"));
  }
  if (L.spread > 0 && !L.extra_branches.empty())
    throw Error("[" + sec + "] spread > 0 (a slider continuum, iwan) with further branches T0_2 ...: one or the other");
  if (L.gap > 0 && (!L.extra_branches.empty() || L.spread > 0 || get("T0s") > 0 || get("x_p") > 0))
    throw Error("[" + sec + "] gap > 0 (a play, element clearance) sits in series with one slider and a linear spring: not with T0_2 ..., "
                "spread, T0s or x_p");
  L.load_dependent = f.choice_or_default(s, sec, "load_dependent") == "yes";
  L.mu = get("mu");
  L.pendulum_length = get("pendulum_length");
  return L;
}
}  // namespace

Parameters Parameters::read(const std::filesystem::path& path) {
  return from(io::read_param_file(path, wagon_schema()));
}

Parameters Parameters::from(io::ParamFile file) {
  const auto s = wagon_schema();
  Parameters P;
  P.file_ = std::move(file);
  const io::ParamFile& f = P.file_;
  auto get = [&](const char* sec, const char* n) { return f.get_or_default(s, sec, n); };
  WagonParams& v = P.v_;
  v.body_mass = get("carbody", "mass"), v.com_x = get("carbody", "com_x"), v.com_y = get("carbody", "com_y");
  v.com_z = get("carbody", "com_z"), v.I_roll = get("carbody", "I_roll"), v.I_pitch = get("carbody", "I_pitch");
  v.I_yaw = get("carbody", "I_yaw");
  v.wheelbase = get("geometry", "wheelbase"), v.box_half_track = get("geometry", "box_half_track");
  v.attachment_z = get("geometry", "attachment_z"), v.wheel_diameter = get("geometry", "wheel_diameter");
  v.freight_mass = get("freight", "mass"), v.freight_density = get("freight", "density");
  v.floor_length = get("freight", "floor_length"), v.floor_width = get("freight", "floor_width");
  v.floor_height = get("freight", "floor_height"), v.max_height = get("freight", "max_height");
  v.wheelset_mass = get("wheelset", "mass"), v.wheelset_I_yaw = get("wheelset", "I_yaw");
  const std::string vm = f.choice_or_default(s, "suspension.vertical", "model");
  v.vertical = vm == "linear" ? VerticalModel::linear : (vm == "parabolic" ? VerticalModel::parabolic : VerticalModel::leaf);
  const char* vs = "suspension.vertical";
  v.kz = get(vs, "k"), v.cz = get(vs, "c"), v.kz2 = get(vs, "k2"), v.knee = get(vs, "knee");
  v.k_env = get(vs, "k_env"), v.F_c = get(vs, "F_c"), v.beta = get(vs, "beta");
  v.lateral = link_set(f, s, "suspension.lateral");
  v.longitudinal = link_set(f, s, "suspension.longitudinal");
  // Each axle box's links: its own section where the file has one, key by key over the common.
  for (size_t i = 0; i < kBoxes.size(); ++i) {
    const std::string lat = "suspension.lateral." + std::string(kBoxes[i]), lon = "suspension.longitudinal." + std::string(kBoxes[i]);
    if (f.has(lat) || f.choices.count(lat)) v.lateral_box[i] = link_set(f, s, lat);
    if (f.has(lon) || f.choices.count(lon)) v.longitudinal_box[i] = link_set(f, s, lon);
  }
  v.gap_lat = get("impact", "gap_lateral"), v.gap_long = get("impact", "gap_longitudinal");
  v.k_stop = get("impact", "k_stop"), v.c_stop = get("impact", "c_stop");
  v.gauge = get("contact", "gauge"), v.flange_back = get("contact", "flange_back"), v.rail_cant = get("contact", "cant");
  v.r0 = get("contact", "r0"), v.mu_wr = get("contact", "mu"), v.E = get("contact", "E"), v.nu = get("contact", "nu");
  v.table_y_max = get("contact", "table_y_max"), v.table_step = get("contact", "table_step");
  v.creep_law = f.choice_or_default(s, "contact", "creep_law");
  v.normal_contact = f.choice_or_default(s, "contact", "normal_contact");
  return P;
}

}  // namespace uicfit::wagon
