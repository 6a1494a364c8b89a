#pragma once
// Wheel and rail profiles as measuring devices and simulators write them: MiniProf (.whl, .ban:
// the Key=Value header with ColumnDef, and the older "MINIPROF" / "#MINIWHEELPROF" text files;
// .mpt multi-part files, their first profile), SIMPACK (.prw, .prr: header and spline blocks,
// the spline options applied in the format's order) and uicfit's own CSV (y_mm, z_mm). The
// format is taken from the content, not the extension.
//
// Every profile comes out in uicfit's convention (contact/profiles.hpp), whatever the file's:
//  - wheel: y with the flange at +y, origin at the tape circle (SIMPACK: the file's origin;
//    MiniProf: 70 mm from the flange back, where EN 13715 puts it, z(0) = 0), z = radius
//    increase (the flange tip is the largest z; the side faces are the smallest);
//  - rail: uncanted, z downward, the top at z = 0, u = 0 at the head's centre 14 mm below the top,
//    the gauge side at -u. A file of a canted rail (1:20, 1:30, 1:40) is recognised by its head:
//    the centres of its widths drift with depth by the cant; it is rotated back, and the side the
//    head leans to is the gauge side. An uncanted file keeps its format's side (SIMPACK: gauge at
//    +y, MiniProf: field at +X, as the Manchester benchmark's files show).
// What was found and done is in `notes`.
#include <filesystem>
#include <string>
#include <vector>

#include "contact/profiles.hpp"

namespace uicfit::contact {

enum class ProfileRole { wheel, rail };
const char* to_string(ProfileRole r);

// Reads a profile file of any supported format for the given role. Errors (uicfit::Error) name
// the file and line: a missing header block, a malformed or out-of-order point, a file of the
// other role (a rail given as the wheel), too few points.
TableProfile read_profile_file(const std::filesystem::path& file, ProfileRole role, std::vector<std::string>* notes = nullptr);

}  // namespace uicfit::contact
