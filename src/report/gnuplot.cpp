#include "report/gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/param_spec.hpp"
#include "io/text_file.hpp"

extern char** environ;

namespace uicfit::report {
namespace fs = std::filesystem;

namespace {
// A colour-blind-safe palette (Okabe-Ito).
const char* kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#A0A0A0"};
constexpr int kPaletteSize = sizeof kPalette / sizeof kPalette[0];

std::string quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += "''";
    else o += c;
  }
  return o + "'";
}

// Runs gnuplot on `script` inside `dir` (relative paths in the script resolve there), output
// to `log`. No shell, no change of this process's working directory.
int run_gnuplot(const fs::path& dir, const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addchdir_np(&fa, dir.c_str());
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  std::string prog = "gnuplot", arg = script.string();
  char* argv[] = {prog.data(), arg.data(), nullptr};
  pid_t pid;
  const int rc = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string plot_commands(const Figure& fig, const std::string& data_file) {
  std::ostringstream g;
  double total = 0;
  for (const auto& p : fig.panels) total += p.height;
  g << "set multiplot" << (fig.title.empty() ? "" : " title " + quote(fig.title) + " noenhanced font ',13'") << "\n";
  double top = fig.title.empty() ? 0.98 : 0.93;
  const double avail = top - 0.02;
  int block = 0;
  for (const auto& p : fig.panels) {
    const double h = avail * p.height / total;
    g << "set origin 0," << top - h << "\nset size 1," << h << "\n";
    g << "set title " << quote(p.title) << "\nset key " << p.key << "\n";
    g << "set xlabel " << quote(p.xlabel) << "\nset ylabel " << quote(p.ylabel) << "\n";
    if (p.xrange) g << "set xrange [" << format_double(p.xrange->first) << ":" << format_double(p.xrange->second) << "]\n";
    else g << "set xrange [*:*]\n";
    if (p.yrange) g << "set yrange [" << format_double(p.yrange->first) << ":" << format_double(p.yrange->second) << "]\n";
    else g << "set yrange [*:*]\n";
    if (p.logx) g << "set logscale x\n";
    if (p.logy) g << "set logscale y\n";
    if (p.xdate) g << "set xdata time\nset timefmt '%s'\nset format x '%Y-%m-%d'\nset xtics rotate by -30\n";
    if (p.three_d) g << "set zlabel " << quote(p.zlabel) << " rotate parallel\nset view 60,30\nset ticslevel 0\n";
    g << (p.three_d ? "splot " : "plot ");
    for (size_t i = 0; i < p.series.size(); ++i) {
      const auto& s = p.series[i];
      // A 2-D series with z carries error bars (yerrorbars: the half-width in the third column).
      g << (i ? ", " : "") << quote(data_file) << " index " << block++ << (p.three_d || !s.z.empty() ? " using 1:2:3" : " using 1:2")
        << " with " << s.style << " lc rgb '" << kPalette[s.color % kPaletteSize] << "' title " << quote(s.title);
    }
    g << "\n";
    if (p.three_d) g << "unset zlabel\n";
    if (p.xdate) g << "set xdata\nset format x '%g'\nset xtics norotate\n";
    if (p.logx || p.logy) g << "unset logscale\n";
    top -= h;
  }
  g << "unset multiplot\n";
  return g.str();
}
}  // namespace

Series thin(Series s, size_t max_points) {
  if (s.x.size() <= max_points) return s;
  const size_t k = (s.x.size() + max_points - 1) / max_points;
  Series o = s;
  o.x.clear(), o.y.clear(), o.z.clear();
  for (size_t i = 0; i < s.x.size(); i += k) {
    o.x.push_back(s.x[i]), o.y.push_back(s.y[i]);
    if (!s.z.empty()) o.z.push_back(s.z[i]);
  }
  return o;
}

FigureFiles render(const Figure& fig, const fs::path& dir) {
  FigureFiles out;
  fs::create_directories(dir);
  const fs::path data = dir / (fig.name + ".dat"), script = dir / (fig.name + ".gp");
  std::ostringstream d;
  // Figures of very long records stay light: every series keeps at most 20000 points.
  for (const auto& p : fig.panels)
    for (const auto& full : p.series) {
      const Series s = thin(full, 20000);
      d << "# " << s.title << "\n";
      for (size_t i = 0; i < s.x.size(); ++i) {
        d << format_double(s.x[i]) << " " << format_double(s.y[i]);
        if (p.three_d || !s.z.empty()) d << " " << format_double(s.z.at(i));
        d << "\n";
      }
      d << "\n\n";
    }
  io::write_file_atomic(data, d.str());
  out.svg = dir / (fig.name + ".svg");
  out.png = dir / (fig.name + ".png");
  const fs::path svg_tmp = dir / ("." + fig.name + ".svg.part"), png_tmp = dir / ("." + fig.name + ".png.part");
  std::ostringstream g;
  g << "# " << fig.name << ": made by uicfit; data in " << data.filename().string() << "\n"
    << "set encoding utf8\nset grid lc rgb '#dddddd'\nset key top right box opaque\nset border lc rgb '#444444'\n"
    << "set style line 1 lw 1.5\nset format y '%g'\n";
  const std::string body = plot_commands(fig, data.filename().string());
  g << "set terminal svg size " << fig.width << "," << fig.height << " dynamic enhanced font 'Helvetica,11' linewidth 1.2\n"
    << "set output " << quote(svg_tmp.filename().string()) << "\n" << body << "unset output\n"
    << "set terminal pngcairo size " << fig.width << "," << fig.height << " enhanced font 'Helvetica,10' linewidth 1.2\n"
    << "set output " << quote(png_tmp.filename().string()) << "\n" << body << "unset output\n";
  io::write_file_atomic(script, g.str());
  const fs::path log = dir / ("." + fig.name + ".log");
  const int rc = run_gnuplot(dir, script.filename(), fs::absolute(log));
  std::string log_text;
  {
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    log_text = ss.str();
  }
  std::error_code ec;
  fs::remove(log, ec);
  if (rc != 0 || !fs::exists(svg_tmp) || !fs::exists(png_tmp)) {
    fs::remove(svg_tmp, ec), fs::remove(png_tmp, ec);
    out.error = rc == -1 ? "gnuplot could not be started (is gnuplot-nox installed?)"
                         : "gnuplot failed (exit " + std::to_string(rc) + "): " + log_text.substr(0, 500);
    return out;
  }
  fs::rename(svg_tmp, out.svg);
  fs::rename(png_tmp, out.png);
  out.ok = true;
  return out;
}

}  // namespace uicfit::report
