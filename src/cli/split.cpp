// uicfit split: the tests of one continuous recording as records of their own.
#include <iostream>
#include <memory>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/tests_in_record.hpp"
#include "io/measurement.hpp"
#include "io/text_file.hpp"

namespace uicfit::cli {
namespace fs = std::filesystem;

namespace {

struct SplitOptions {
  std::string path;
  std::string out;
  bool list = false;
};

std::string cell(double v, int digits) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// One test as a plain record: s, mm, N; a gap row keeps its time and leaves its cells empty.
void write_test(const Measurement& m, const fit::FoundTest& f, const fs::path& dir, const Measurement& whole) {
  const Measurement w = cut_window(m, f.window);
  const bool force = !w.force.empty();
  std::string csv = force ? "t,x,F\n" : "t,x\n";
  size_t g = 0;
  for (size_t i = 0; i < w.t.size(); ++i) {
    while (g < w.gaps.size() && w.gaps[g].t < w.t[i]) csv += cell(w.gaps[g++].t - f.window.start, 9) + (force ? ",,\n" : ",\n");
    csv += cell(w.t[i] - f.window.start, 9) + "," + cell(w.x[i] * 1e3, 9);
    if (force) csv += "," + cell(w.force[i], 6);
    csv += "\n";
  }
  const fs::path data = dir / (f.window.name + ".csv"), toml = dir / (f.window.name + ".toml");
  for (const auto& p : {data, toml})
    if (fs::exists(p)) throw Error(Location{p.string()}, "exists already: split never overwrites a record");
  std::string s = "# One test of " + whole.csv_path.filename().string() + " (sha256 " + io::sha256_file(whole.csv_path) +
                  "), cut by 'uicfit split':\n# " + num::plain(f.window.start, 9) + " to " + num::plain(f.window.end, 9) +
                  " s of the recording; time here from the window's start.\n\n";
  s += "[test]\nname = \"" + f.window.name + "\"\nkind = \"" + to_string(m.kind) + "\"\ndirection = \"" + to_string(m.direction) + "\"\n\n";
  s += "[rig]\n";
  if (m.mass > 0) s += "mass = " + num::plain(m.mass, 10) + "  # kg\n";
  if (m.vertical_load) s += "vertical_load = " + num::plain(*m.vertical_load, 10) + "  # N\n";
  s += std::string("\n[channels]\ntime = \"t\"\ndisplacement = \"x\"\n") + (force ? "force = \"F\"\n" : "");
  s += std::string("\n[units]\ntime = \"s\"\ndisplacement = \"mm\"\n") + (force ? "force = \"N\"\n" : "");
  io::write_file_atomic(data, csv);
  io::write_file_atomic(toml, s);
  std::cout << data.string() << "\n";
}

}  // namespace

void add_split(CLI::App& app, Action& run) {
  auto o = std::make_shared<SplitOptions>();
  auto* sub = app.add_subcommand(
      "split",
      "Find the tests in one continuous recording (each release of a decay rig, each excitation block of a\n"
      "forced test between pauses of 0.5 s or more), print their windows, and write each as a record of\n"
      "its own: NAME@START.csv (t s, x mm, F N) and NAME@START.toml, named by the test's start [s] on the\n"
      "recording's clock. The recording needs its sidecar (uicfit sidecar). Never overwrites a file.");
  sub->add_option("recording", o->path, "the recording (data file or its TOML sidecar)")->required();
  sub->add_option("--out", o->out, "folder for the tests (default: beside the recording)");
  sub->add_flag("--list", o->list, "print the windows only, write nothing");
  sub->callback([o, &run] {
    run = [o] {
      const Measurement m = read_measurement(o->path);
      const auto found = fit::find_tests(m);
      std::cerr << m.csv_path.string() << ": " << (found.empty() ? std::string("no test found") : fit::describe_tests(m, found)) << "\n";
      for (const auto& f : found)
        std::cerr << "  " << f.window.name << "  " << num::plain(f.window.start, 6) << " to " << num::plain(f.window.end, 6) << " s"
                  << (m.kind == TestKind::decay ? "  (released at " + num::plain(f.release, 6) + " s)" : std::string()) << "\n";
      if (found.empty()) return kExitFailed;
      if (o->list) return kExitOk;
      const fs::path dir = o->out.empty() ? m.csv_path.parent_path() : fs::path(o->out);
      fs::create_directories(dir);
      for (const auto& f : found) write_test(m, f, dir, m);
      return kExitOk;
    };
  });
}

}  // namespace uicfit::cli
