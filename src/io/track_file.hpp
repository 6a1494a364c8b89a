#pragma once
// A measured track geometry as recording cars export it: one row per position, the chainage and
// the irregularities, in any text dialect the rig records may use (io/dialect.hpp: ',' ';' tab or
// blanks, decimal comma, a preamble, a unit row, UTF-8 or Latin-1, CRLF), detected from the file
// or declared in a sidecar NAME.toml beside it ([format] as for rig records; [units] chainage =
// "m" | "km", the irregularities "mm" | "m").
//
//   chainage_m,alignment_mm,vertical_mm,cross_level_mm[,gauge_mm]        (uicfit's own)
//   Km [km];Richtung [mm];Höhe [mm];Überhöhung [mm];Spurweite [mm]       (a German export)
//
// Columns by name, English or German: chainage (s, position, station, km, Kilometer, Station,
// Lage), alignment (lateral, Richtung, Pfeilhöhe), vertical (level, Höhe, Längshöhe), cross-level
// (cant, Überhöhung, Querhöhe), gauge (Spurweite); the unit from the header cell, its suffix, the
// unit row or the sidecar, never guessed. alignment: lateral, both rails together, positive to
// the left; vertical: positive up; cross-level: the right rail's height over the left one's;
// gauge: the deviation from the nominal gauge. Values are converted to SI (m) here, then checked
// against plausible ranges (kTrackRanges): a chainage in km written under a metre header (a file
// of 0.2 m), or millimetres under a metre header, is refused with what it looks like.
#include <filesystem>
#include <string>
#include <vector>

#include "common/param_spec.hpp"

namespace uicfit::io {

// What a track file can physically hold, declared once (the checks and their messages read them).
inline constexpr ParamSpec kTrackRanges[] = {
    {"chainage_step", "m", "median distance between the file's rows (recording cars: 0.25 to 1 m)", 0.25, 1e-3, 10.0},
    {"irregularity", "m", "largest |alignment|, |vertical|, |cross-level| or |gauge| deviation of running track", 5e-3, 0.0, 0.1},
};

struct TrackGeometry {
  std::vector<double> s, alignment, vertical, cross_level, gauge;  // m; gauge empty when not given
  std::vector<std::string> notes;  // how the file was read: dialect, columns, units
};

// Throws Error naming the file, line and column of the first bad value, or the range a value
// leaves.
TrackGeometry read_track_geometry(const std::filesystem::path& path);

// Error unless the track positions [s0, s1] (m) a run covers lie inside the file's chainage.
void check_track_covers(const TrackGeometry& g, const std::filesystem::path& path, double s0, double s1);

}  // namespace uicfit::io
