#include "common/units.h"

#include "common/error.h"

namespace arthro {

LengthUnit parse_length_unit(std::string_view text, const std::string& what) {
  if (text == "mm") return LengthUnit::mm;
  if (text == "m") return LengthUnit::m;
  if (text == "in") return LengthUnit::in;
  throw InputError(what + ": unknown length unit '" + std::string(text) + "' (expected mm, m or in)");
}

std::string to_string(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::mm: return "mm";
    case LengthUnit::m: return "m";
    case LengthUnit::in: return "in";
  }
  return "?";
}

double metres_per(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::mm: return 1e-3;
    case LengthUnit::m: return 1.0;
    case LengthUnit::in: return 0.0254;
  }
  return 1.0;
}

LengthUnit likely_unit_for_bone_extent(double diagonal) {
  // A human bone is roughly 10 mm to 1 m across. Written in metres that is 0.01-1; in
  // millimetres 10-1000. Inches (0.4-40) overlap both, so only m and mm are suggested.
  if (diagonal < 2.0) return LengthUnit::m;
  return LengthUnit::mm;
}

}  // namespace arthro
