#pragma once
// Numbers as text for files arthro writes: the shortest form that reads back to the same double.
#include <string>

namespace arthro {

/// Appends the shortest decimal text of `x` that parses back to exactly `x` (std::to_chars).
void append_number(std::string& out, double x);

/// The same as a new string.
std::string number_text(double x);

}  // namespace arthro
