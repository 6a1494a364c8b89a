#pragma once
// Shared helpers for the test programs: scratch folders and small files.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace uicfit::test {

inline std::filesystem::path scratch_dir(const std::string& name) {
  static std::mt19937_64 rng{std::random_device{}()};
  auto p = std::filesystem::temp_directory_path() /
           ("uicfit-test-" + name + "-" + std::to_string(rng() % 1000000000));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

inline void write(const std::filesystem::path& p, const std::string& s) {
  std::ofstream o(p, std::ios::binary);
  o << s;
}

// DIR/NAME.csv (the given text, header "t,x", seconds and millimetres) and its sidecar for a
// lateral decay test of the given moving mass; returns the CSV's path.
inline std::filesystem::path write_decay_recording(const std::filesystem::path& dir, const std::string& name, double mass,
                                                   const std::string& csv) {
  const auto stem = dir / name;
  write(stem.string() + ".csv", csv);
  write(stem.string() + ".toml", "[test]\nname = \"" + name + "\"\nkind = \"decay\"\ndirection = \"lateral\"\n\n[rig]\nmass = " +
                                     std::to_string(mass) +
                                     "\n\n[channels]\ntime = \"t\"\ndisplacement = \"x\"\n\n[units]\ntime = \"s\"\n"
                                     "displacement = \"mm\"\n");
  return stem.string() + ".csv";
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream i(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(i), {}};
}

inline std::filesystem::path source_dir() { return UICFIT_SOURCE_DIR; }

// The manual: README.md and the guide's pages (docs/*.md, by name), one text. The tests that hold
// published numbers search it, so that a number may sit on any page but nowhere unchecked.
// CHANGELOG.md, which keeps the old values, is not part of it.
inline std::vector<std::filesystem::path> manual_pages() {
  std::vector<std::filesystem::path> pages{source_dir() / "README.md"};
  std::vector<std::filesystem::path> docs;
  for (const auto& e : std::filesystem::directory_iterator(source_dir() / "docs"))
    if (e.path().extension() == ".md") docs.push_back(e.path());
  std::sort(docs.begin(), docs.end());
  pages.insert(pages.end(), docs.begin(), docs.end());
  return pages;
}
inline std::string manual_text() {
  std::string text;
  for (const auto& p : manual_pages()) text += slurp(p) + "\n";
  return text;
}
// The manual as one line (line ends as spaces), for patterns that a sentence's line breaks would cut.
inline std::string manual_one_line() {
  std::string text = manual_text();
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

// The size of a statistical study over noise realisations or seeds. The main job runs it at full
// size (scripts/validation-figures sets UICFIT_FULL_STUDIES; the published counts are its), the
// test suite at the quick size, which keeps the suite's time; the bounds scale with it
// (binomial_band). UICFIT_STUDY_RUNS sets any size by hand.
// The sanitizer build (scripts/sanitize, ten to twenty times slower) runs `sanitizer` realisations
// where a study gives that size (default: the quick size): its purpose is the memory and
// undefined-behaviour checks along every path the study takes, which a few realisations walk as
// well as 200 (issue 45: the 200-realisation element studies ran past 23 and 31 minutes there).
inline int study_size(int full, int quick, int sanitizer = 0) {
  if (const char* n = std::getenv("UICFIT_STUDY_RUNS"); n && *n) return std::atoi(n);
  if (const char* f = std::getenv("UICFIT_FULL_STUDIES"); f && *f && std::string(f) != "0") return full;
#ifdef UICFIT_SANITIZER_BUILD
  if (sanitizer > 0) return sanitizer;
#endif
  (void)sanitizer;
  return quick;
}

// The counts of n trials of probability p within z binomial standard deviations of p n: an
// exact 95 % interval covers the truth a count inside the band but for z = 2.9 four times in a
// thousand; one too narrow or too wide by 2 points (n = 1000) or 4.5 points (n = 200) falls out.
struct Band {
  int lo, hi;
};
inline Band binomial_band(int n, double p = 0.95, double z = 2.9) {
  const double sd = std::sqrt(n * p * (1 - p));
  return {static_cast<int>(std::lround(p * n - z * sd)), static_cast<int>(std::lround(p * n + z * sd))};
}

// The series a validation test compares, written as NAME.csv (with the given header) into the
// folder that UICFIT_VALIDATION_DATA names, so that the main job draws exactly what the test holds
// (scripts/validation-figures, docs/validation.md). Without the variable nothing is written.
class ValidationData {
 public:
  ValidationData(const std::string& name, const std::string& header) {
    const char* dir = std::getenv("UICFIT_VALIDATION_DATA");
    if (!dir || !*dir) return;
    std::filesystem::create_directories(dir);
    out_.open(std::filesystem::path(dir) / (name + ".csv"));
    out_.precision(10);
    out_ << header << "\n";
  }
  bool on() const { return out_.is_open(); }
  void row(std::initializer_list<double> values) {
    if (!on()) return;
    const char* sep = "";
    for (double v : values) out_ << sep << v, sep = ",";
    out_ << "\n";
  }

 private:
  std::ofstream out_;
};

}  // namespace uicfit::test
