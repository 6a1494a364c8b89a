#pragma once
// A rig recording (CSV + TOML sidecar) converted to SI units. Unit conversion happens here and
// nowhere else.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace uicfit {

enum class TestKind { decay, forced };
enum class Direction { lateral, longitudinal };
const char* to_string(TestKind k);
const char* to_string(Direction d);

struct Measurement {
  std::string name;
  TestKind kind = TestKind::decay;
  Direction direction = Direction::lateral;
  double mass = 0;                     // kg, moving mass of the rig
  std::optional<double> vertical_load; // N on the suspension position
  std::vector<double> t;               // s
  std::vector<double> x;               // m
  std::vector<double> force;           // N (forced tests; empty otherwise)
  double sample_rate = 0;              // Hz, from the median step
  std::filesystem::path csv_path, toml_path;
  std::vector<std::string> warnings;   // e.g. irregular sampling

  double duration() const { return t.empty() ? 0.0 : t.back() - t.front(); }
};

inline constexpr std::size_t kMinSamples = 20;

// Reads a test from the path of its CSV or of its TOML sidecar (same stem, same folder).
Measurement read_measurement(const std::filesystem::path& path);

}  // namespace uicfit
