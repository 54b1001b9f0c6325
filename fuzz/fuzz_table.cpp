// libFuzzer target: CSV tables (goniometer calibration, sessions, parameter tables) and the
// manual marker syntax. Only InputError may come out.
#include <cstdint>
#include <string>

#include "common/csv.h"
#include "common/error.h"
#include "imaging/goniometer.h"
#include "imaging/triangle.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const arthro::CsvTable t = arthro::parse_csv(text, "fuzz.csv");
    for (std::size_t r = 0; r < t.rows.size(); ++r)
      for (int c = 0; c < static_cast<int>(t.header.size()); ++c) try {
          (void)t.number(r, c);
        } catch (const arthro::InputError&) {
        }
    if (t.column("angle_deg") >= 0 && t.column("voltage_V") >= 0) (void)arthro::imaging::fit_goniometer(t);
  } catch (const arthro::InputError&) {
  }
  try {
    const auto m = arthro::imaging::parse_markers(text.substr(0, text.find('\n')), "--markers");
    (void)arthro::imaging::measure_triangle(m, "fuzz");
  } catch (const arthro::InputError&) {
  }
  return 0;
}
