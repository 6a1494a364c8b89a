#pragma once
// A rig recording (a data file + its TOML sidecar) converted to SI units. Unit conversion happens
// here and nowhere else. The data file is text in any dialect the sidecar's [format] records
// (io/dialect.hpp), or HDF5 or a MATLAB MAT-file (io/binary_data.hpp).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace uicfit {

enum class TestKind { decay, forced };
enum class Direction { lateral, longitudinal };
const char* to_string(TestKind k);
const char* to_string(Direction d);

// A sample the recorder did not take (an empty cell, NaN, an overload marker): its row is left out
// of the record (never interpolated), and said where.
struct Gap {
  double t = 0;          // s, the row's time on the record's axis
  long row = 0;          // the file's line (text) or row (sheet, JSON)
  std::string channel;   // "displacement", "force"
  std::string marker;    // the cell as written ("", "NaN", "OVL")
};
// More gaps than this share of the rows is no record to fit: refused.
inline constexpr double kMaxGapShare = 0.05;

// A test inside a longer recording: its span on the recording's time axis.
struct Window {
  std::string name;
  double start = 0, end = 0;  // s
};

struct Measurement {
  std::string name;
  TestKind kind = TestKind::decay;
  Direction direction = Direction::lateral;
  double mass = 0;                     // kg, moving mass of the rig (0: not given, forced tests only)
  std::optional<double> vertical_load; // N on the suspension position
  std::vector<double> t;               // s
  std::vector<double> x;               // m
  std::vector<double> force;           // N (forced tests; decays when they have a force channel)
  double sample_rate = 0;              // Hz, from the median step
  std::filesystem::path csv_path, toml_path;  // csv_path: the data file, whatever its format
  std::vector<std::string> warnings;   // e.g. irregular sampling
  // How the file was read: the dialect or binary format, and each channel's column and unit with
  // where the unit came from ("time: column 'Zeit', ms (sidecar; the unit row agrees)").
  std::vector<std::string> format_notes;
  std::vector<Gap> gaps;               // rows left out (never interpolated)
  std::vector<Window> windows;         // the sidecar's [[windows]]: several tests in one recording

  double duration() const { return t.empty() ? 0.0 : t.back() - t.front(); }
};

inline constexpr std::size_t kMinSamples = 20;

// Reads a test from the path of its data file or of its TOML sidecar (same stem, same folder;
// the sidecar's [format] file names a data file of another name).
Measurement read_measurement(const std::filesystem::path& path);

// The samples of `m` in [w.start, w.end], as a test of its own named w.name (its gaps with it).
Measurement cut_window(const Measurement& m, const Window& w);
// The tests of a recording: one per [[windows]] of its sidecar, else the recording itself.
std::vector<Measurement> read_tests(const std::filesystem::path& path);

}  // namespace uicfit
