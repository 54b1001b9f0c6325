#pragma once
// Length units at file and flag boundaries. Inside the code everything is SI (metres).
#include <string>
#include <string_view>

namespace arthro {

enum class LengthUnit { mm, m, in };

/// Parses "mm", "m" or "in"; throws InputError naming `what` (a flag or key) otherwise.
LengthUnit parse_length_unit(std::string_view text, const std::string& what);

/// The name used in files and flags: "mm", "m", "in".
std::string to_string(LengthUnit unit);

/// Metres per one `unit`.
double metres_per(LengthUnit unit);

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;

/// The unit a bone-sized object of the given bounding-box diagonal (in file units) was most
/// likely written in, assuming bones are 10 mm to 1 m across. Used to warn on a likely mix-up.
LengthUnit likely_unit_for_bone_extent(double diagonal_in_file_units);

}  // namespace arthro
