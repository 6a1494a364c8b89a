#pragma once
// Small text helpers the readers share (ASCII rules: the files' non-ASCII bytes pass unchanged).
#include <cctype>
#include <string>
#include <string_view>

namespace uicfit {

inline std::string_view trim_view(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

inline std::string lower_ascii(std::string_view s) {
  std::string o(s);
  for (char& c : o)
    if (static_cast<unsigned char>(c) < 0x80) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

}  // namespace uicfit
