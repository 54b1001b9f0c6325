#include "common/number_text.h"

#include <charconv>

namespace arthro {

void append_number(std::string& out, double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

std::string number_text(double x) {
  std::string s;
  append_number(s, x);
  return s;
}

}  // namespace arthro
