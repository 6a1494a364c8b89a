#pragma once
// One project error type. It carries where the problem is (file, line, column) when known,
// so that the CLI can print one clear message and choose the exit code.
#include <optional>
#include <stdexcept>
#include <string>

namespace uicfit {

struct Location {
  std::string file;
  std::optional<long> line = {};  // 1-based
  std::optional<std::string> column = {};  // column name or key path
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
    if (w.column) s += ": column '" + *w.column + "'";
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
