#include "io/timestamp.hpp"

#include <cctype>

#include "common/strings.hpp"

namespace uicfit::io {

namespace {

// Howard Hinnant's days_from_civil: days since 1970-01-01 of a proleptic Gregorian date.
long days_from_civil(long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m > 2 ? m - 3 : m + 9) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long>(doe) - 719468;
}

struct Cursor {
  std::string_view s;
  size_t i = 0;
  bool end() const { return i >= s.size(); }
  char peek() const { return end() ? '\0' : s[i]; }
  bool eat(char c) {
    if (peek() != c) return false;
    ++i;
    return true;
  }
  // Exactly n digits (n > 0), or between lo and hi digits when n == 0.
  std::optional<long> digits(size_t lo, size_t hi) {
    size_t k = 0;
    long v = 0;
    while (k < hi && !end() && std::isdigit(static_cast<unsigned char>(peek()))) v = v * 10 + (s[i++] - '0'), ++k;
    if (k < lo) return std::nullopt;
    return v;
  }
};

bool valid_date(long y, long m, long d) {
  static constexpr int kDays[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return y >= 1900 && y <= 9999 && m >= 1 && m <= 12 && d >= 1 && d <= kDays[m - 1];
}

// "YYYY-MM-DD", "YYYY/MM/DD" or "DD.MM.YYYY" at the cursor; the date's days since 1970.
std::optional<long> date_at(Cursor& c) {
  const size_t start = c.i;
  if (auto a = c.digits(4, 4); a && (c.peek() == '-' || c.peek() == '/')) {
    const char sep = c.s[c.i++];
    auto m = c.digits(1, 2);
    if (m && c.eat(sep))
      if (auto d = c.digits(1, 2); d && valid_date(*a, *m, *d)) return days_from_civil(*a, static_cast<unsigned>(*m), static_cast<unsigned>(*d));
    return std::nullopt;
  }
  c.i = start;
  if (auto d = c.digits(1, 2); d && c.eat('.'))
    if (auto m = c.digits(1, 2); m && c.eat('.'))
      if (auto y = c.digits(4, 4); y && valid_date(*y, *m, *d)) return days_from_civil(*y, static_cast<unsigned>(*m), static_cast<unsigned>(*d));
  c.i = start;
  return std::nullopt;
}

// "hh:mm:ss[.fff]" at the cursor, in seconds since midnight.
std::optional<double> clock_at(Cursor& c) {
  auto h = c.digits(1, 2);
  if (!h || !c.eat(':')) return std::nullopt;
  auto m = c.digits(2, 2);
  if (!m || !c.eat(':')) return std::nullopt;
  auto sec = c.digits(2, 2);
  if (!sec || *h > 23 || *m > 59 || *sec > 60) return std::nullopt;
  double v = *h * 3600.0 + *m * 60.0 + static_cast<double>(*sec);
  if (c.peek() == '.' || c.peek() == ',') {
    ++c.i;
    double scale = 0.1;
    size_t k = 0;
    while (!c.end() && std::isdigit(static_cast<unsigned char>(c.peek()))) v += scale * (c.s[c.i++] - '0'), scale *= 0.1, ++k;
    if (k == 0 || k > 12) return std::nullopt;
  }
  return v;
}

// "Z", "+01:00", "-0500", "+01" at the cursor: the offset east of UTC in seconds (0 when none).
std::optional<double> offset_at(Cursor& c) {
  if (c.end()) return 0.0;
  if (c.eat('Z') || c.eat('z')) return 0.0;
  const char sign = c.peek();
  if (sign != '+' && sign != '-') return std::nullopt;
  ++c.i;
  auto h = c.digits(2, 2);
  if (!h) return std::nullopt;
  long m = 0;
  if (c.eat(':')) {
    auto mm = c.digits(2, 2);
    if (!mm) return std::nullopt;
    m = *mm;
  } else if (!c.end()) {
    auto mm = c.digits(2, 2);
    if (!mm) return std::nullopt;
    m = *mm;
  }
  if (*h > 14 || m > 59) return std::nullopt;
  return (sign == '+' ? 1.0 : -1.0) * (*h * 3600.0 + m * 60.0);
}

}  // namespace

std::optional<Stamp> parse_stamp(std::string_view text) {
  Cursor c{trim_view(text)};
  if (c.s.empty() || c.s.size() > 64) return std::nullopt;
  Stamp st;
  if (auto days = date_at(c)) {
    if (!(c.eat('T') || c.eat(' '))) return std::nullopt;
    while (c.eat(' ')) {}
    st.dated = true;
    st.day = *days;
  }
  const auto clock = clock_at(c);
  if (!clock) return std::nullopt;
  const auto off = offset_at(c);
  if (!off || !c.end()) return std::nullopt;
  if (!st.dated && *off != 0.0 && c.s.back() != 'Z') return std::nullopt;  // an offset belongs to a date-time
  st.tod = *clock - *off;
  return st;
}

std::vector<double> seconds_from_first(std::span<const Stamp> stamps, std::vector<size_t>* day_rolls) {
  std::vector<double> t(stamps.size());
  if (stamps.empty()) return t;
  double carry = 0;
  for (size_t i = 0; i < stamps.size(); ++i) {
    const double raw = static_cast<double>(stamps[i].day - stamps[0].day) * kSecondsPerDay + (stamps[i].tod - stamps[0].tod);
    if (i > 0 && !stamps[i].dated && raw + carry < t[i - 1] - 43200.0) {
      carry += kSecondsPerDay;
      if (day_rolls) day_rolls->push_back(i);
    }
    t[i] = raw + carry;
  }
  return t;
}

}  // namespace uicfit::io
