#pragma once
// The units a recording may be written in, per quantity, with their factor to SI. Declared once:
// the sidecar reader, the dialect sniffer, the header-cell parser and the help texts all read
// this table.
#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace uicfit::io {

enum class Quantity { time, length, force };

// The channels of a recording, in the order every reader keeps them; to_string(q) is the key
// each has in a sidecar's [channels] and [units].
inline constexpr std::array<Quantity, 3> kChannels{Quantity::time, Quantity::length, Quantity::force};

struct UnitDef {
  std::string_view name;   // as written in sidecars ("ms", "µm")
  double to_si;            // factor: value [unit] * to_si = value [SI]
  std::span<const std::string_view> aliases;  // other spellings accepted in files
  // Tried when a file states no unit (io/sidecar.hpp): the SI multiples only. A unit ten or
  // 25.4 times another (daN beside N, in beside mm) would leave two plausible readings of
  // nearly every record, so the others are taken only where the file or an option names them.
  bool guessed = true;
  std::string_view doc = "";  // "international inch", for the units table of docs/data.md
};

std::span<const UnitDef> units_of(Quantity q);
const char* to_string(Quantity q);   // "time", "displacement", "force"
const char* si_unit(Quantity q);     // "s", "m", "N"

// The unit `text` names for quantity q ("[ms]", "(mm)", "msec", "um", "μm" (Greek mu) are
// accepted; brackets, blanks and case of the prefix letters are forgiven where unambiguous).
std::optional<UnitDef> find_unit(Quantity q, std::string_view text);
// The quantity and unit `text` names, when it names a unit of any quantity.
std::optional<std::pair<Quantity, UnitDef>> any_unit(std::string_view text);
// "s | ms | µs | min" for help and error texts.
std::string unit_list(Quantity q);

}  // namespace uicfit::io
