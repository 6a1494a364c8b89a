#pragma once
// Figures through gnuplot, in one house style: a figure is a stack of panels, each with labelled
// axes (units in the labels) and named series. Data and script are written beside the outputs
// so that a figure can be re-made or restyled by hand; SVG and PNG are rendered to temporary
// names and renamed only when gnuplot succeeded.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace uicfit::report {

struct Series {
  std::string title;
  std::vector<double> x, y, z;  // z: the third coordinate of 3-D panels, or a 2-D series' error bar half-widths
  std::string style = "lines";  // gnuplot "with" clause: lines, points pt 7 ps 0.3, ...
  int color = 0;                // index into the house palette (7: light grey, for bands)
};

struct Panel {
  std::string title, xlabel, ylabel, zlabel;
  std::vector<Series> series;
  bool three_d = false;
  double height = 1.0;  // relative
  std::optional<std::pair<double, double>> xrange = {}, yrange = {};
  std::string key = "top right box opaque";  // gnuplot "set key" placement
  bool logx = false, logy = false;           // logarithmic axes (every value positive)
  bool xdate = false;                        // x in seconds since 1970, shown as dates
};

struct Figure {
  std::string name;  // file stem
  std::string title;
  std::vector<Panel> panels;
  int width = 960, height = 600;  // px
};

struct FigureFiles {
  bool ok = false;
  std::filesystem::path svg, png;
  std::string error;  // why the figure could not be made
};

FigureFiles render(const Figure& fig, const std::filesystem::path& dir);

// Keeps every k-th sample so that no series carries more than `max_points` points (render
// applies it to every series).
Series thin(Series s, size_t max_points = 4000);

}  // namespace uicfit::report
