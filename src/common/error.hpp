#pragma once
// One project error type. It carries where the problem is (file, line, column) when known,
// so that the CLI can print one clear message and choose the exit code.
#include <optional>
#include <stdexcept>
#include <string>

namespace uicfit {

// What a Location's name is: a TOML or JSON key path, a CSV column's header, an HDF5 dataset or
// MAT variable, a command-line option.
enum class Named { key, column, dataset, option };

struct Location {
  std::string file;
  std::optional<long> line = {};          // 1-based
  std::optional<std::string> name = {};   // the key path, column header, dataset or option
  std::optional<long> column = {};        // 1-based column number (of a CSV row, or of a TOML line)
  Named named = Named::key;
};

class Error : public std::runtime_error {
 public:
  explicit Error(std::string what) : std::runtime_error(std::move(what)) {}
  Error(Location where, const std::string& what)
      : std::runtime_error(format(where, what)), where_(std::move(where)) {}
  const std::optional<Location>& where() const { return where_; }

  static std::string format(const Location& w, const std::string& what) {
    std::string s = w.file;
    if (w.line) s += ":" + std::to_string(*w.line);
    if (w.line && w.column) s += ":" + std::to_string(*w.column);
    if (w.name) {
      static constexpr const char* kWord[] = {"key", "column", "dataset", "option"};
      s += std::string(": ") + kWord[static_cast<int>(w.named)] + " '" + *w.name + "'";
    } else if (w.column && !w.line) {
      s += ": column " + std::to_string(*w.column);
    }
    return s + ": " + what;
  }

 private:
  std::optional<Location> where_;
};

// A numerical failure (solver or optimiser) is an error too, never a silent garbage number.
class NumericalError : public Error {
 public:
  using Error::Error;
};

}  // namespace uicfit
