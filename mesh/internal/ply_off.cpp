// PLY and OFF readers, shared by point_cloud_io and mesh_io.
#include <cstdio>
#include <bit>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "mesh/internal/parse.h"
#include "mesh/internal/raw_geometry.h"

namespace arthro::mesh::internal {

namespace {


enum class Scalar { i8, u8, i16, u16, i32, u32, f32, f64 };

bool parse_scalar(std::string_view name, Scalar& out) {
  struct Entry { const char* name; Scalar type; };
  static constexpr Entry kTypes[] = {
      {"char", Scalar::i8},     {"int8", Scalar::i8},     {"uchar", Scalar::u8},   {"uint8", Scalar::u8},
      {"short", Scalar::i16},   {"int16", Scalar::i16},   {"ushort", Scalar::u16}, {"uint16", Scalar::u16},
      {"int", Scalar::i32},     {"int32", Scalar::i32},   {"uint", Scalar::u32},   {"uint32", Scalar::u32},
      {"float", Scalar::f32},   {"float32", Scalar::f32}, {"double", Scalar::f64}, {"float64", Scalar::f64}};
  for (const auto& e : kTypes)
    if (name == e.name) { out = e.type; return true; }
  return false;
}

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::i8: case Scalar::u8: return 1;
    case Scalar::i16: case Scalar::u16: return 2;
    case Scalar::i32: case Scalar::u32: case Scalar::f32: return 4;
    case Scalar::f64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Scalar type = Scalar::f32;
  bool is_list = false;
  Scalar count_type = Scalar::u8;
};

struct Element {
  std::string name;
  std::int64_t count = 0;
  std::vector<Property> properties;
};

// Reads binary scalars with bounds checks; errors name the byte offset.
class ByteCursor {
 public:
  ByteCursor(const std::string& bytes, std::size_t pos, bool big_endian, const std::string& file)
      : bytes_(bytes), pos_(pos), swap_(big_endian != (std::endian::native == std::endian::big)), file_(file) {}

  double read(Scalar s) {
    const std::size_t n = scalar_size(s);
    if (pos_ + n > bytes_.size())
      throw InputError(file_, "byte " + std::to_string(pos_), "binary data ends early (truncated file?)");
    unsigned char buf[8];
    std::memcpy(buf, bytes_.data() + pos_, n);
    if (swap_) for (std::size_t i = 0; i < n / 2; ++i) std::swap(buf[i], buf[n - 1 - i]);
    pos_ += n;
    switch (s) {
      case Scalar::i8: { std::int8_t v; std::memcpy(&v, buf, 1); return v; }
      case Scalar::u8: { std::uint8_t v; std::memcpy(&v, buf, 1); return v; }
      case Scalar::i16: { std::int16_t v; std::memcpy(&v, buf, 2); return v; }
      case Scalar::u16: { std::uint16_t v; std::memcpy(&v, buf, 2); return v; }
      case Scalar::i32: { std::int32_t v; std::memcpy(&v, buf, 4); return v; }
      case Scalar::u32: { std::uint32_t v; std::memcpy(&v, buf, 4); return v; }
      case Scalar::f32: { float v; std::memcpy(&v, buf, 4); return v; }
      case Scalar::f64: { double v; std::memcpy(&v, buf, 8); return v; }
    }
    return 0.0;
  }
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  const std::string& bytes_;
  std::size_t pos_;
  bool swap_;
  const std::string& file_;
};

// Reads one value after another from ASCII element lines.
class AsciiValues {
 public:
  explicit AsciiValues(LineCursor& cursor) : cursor_(cursor) {}
  double next(const char* what) {
    while (index_ >= tokens_.size()) {
      std::string_view line;
      if (!cursor_.next(line)) cursor_.fail(std::string("file ends early while reading ") + what);
      tokens_ = split_whitespace(line);
      index_ = 0;
    }
    return parse_finite(tokens_[index_++], cursor_, what);
  }
  // Elements are one per line: drop what is left of the current line.
  void end_record() { tokens_.clear(); index_ = 0; }
  const LineCursor& cursor() const { return cursor_; }

 private:
  LineCursor& cursor_;
  std::vector<std::string_view> tokens_;
  std::size_t index_ = 0;
};

int find_property(const Element& e, std::initializer_list<const char*> names) {
  for (std::size_t i = 0; i < e.properties.size(); ++i)
    for (const char* n : names)
      if (e.properties[i].name == n) return static_cast<int>(i);
  return -1;
}

void fan_split(const std::vector<std::int64_t>& polygon, RawGeometry& raw, const std::string& file,
               const std::string& where) {
  if (polygon.size() < 3) throw InputError(file, where, "face with " + std::to_string(polygon.size()) + " vertices");
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
    for (auto idx : {polygon[0], polygon[k], polygon[k + 1]})
      if (idx < 0 || idx > INT32_MAX) throw InputError(file, where, "vertex index " + std::to_string(idx) + " out of range");
    raw.faces.push_back({static_cast<std::int32_t>(polygon[0]), static_cast<std::int32_t>(polygon[k]),
                         static_cast<std::int32_t>(polygon[k + 1])});
  }
}

}  // namespace

RawGeometry read_ply(const std::string& bytes, const std::string& file) {
  LineCursor cursor(bytes, file);
  std::string_view line;
  if (!cursor.next(line) || trim(line) != "ply") cursor.fail("not a PLY file (first line is not 'ply')");

  enum class Format { ascii, le, be } format = Format::ascii;
  bool have_format = false;
  std::vector<Element> elements;
  bool header_done = false;
  while (cursor.next(line)) {
    auto tok = split_whitespace(line);
    if (tok.empty()) continue;
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (tok.size() < 2) cursor.fail("format line without a format");
      if (tok[1] == "ascii") format = Format::ascii;
      else if (tok[1] == "binary_little_endian") format = Format::le;
      else if (tok[1] == "binary_big_endian") format = Format::be;
      else cursor.fail("unknown PLY format '" + std::string(tok[1]) + "'");
      have_format = true;
    } else if (tok[0] == "element") {
      if (tok.size() != 3) cursor.fail("element line needs a name and a count");
      Element e;
      e.name = std::string(tok[1]);
      // A count larger than the file size cannot be honest: every element takes at least a byte.
      e.count = parse_count(tok[2], cursor, "element count", static_cast<std::int64_t>(bytes.size()));
      elements.push_back(e);
    } else if (tok[0] == "property") {
      if (elements.empty()) cursor.fail("property before any element");
      Property p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        if (!parse_scalar(tok[2], p.count_type) || !parse_scalar(tok[3], p.type))
          cursor.fail("unknown list property types '" + std::string(tok[2]) + " " + std::string(tok[3]) + "'");
        p.name = std::string(tok[4]);
      } else if (tok.size() == 3) {
        if (!parse_scalar(tok[1], p.type)) cursor.fail("unknown property type '" + std::string(tok[1]) + "'");
        p.name = std::string(tok[2]);
      } else {
        cursor.fail("malformed property line");
      }
      elements.back().properties.push_back(p);
    } else if (tok[0] == "end_header") {
      header_done = true;
      break;
    } else {
      cursor.fail("unexpected header line '" + printable_text(line) + "'");
    }
  }
  if (!header_done) cursor.fail("header has no end_header");
  if (!have_format) cursor.fail("header has no format line");

  RawGeometry raw;
  const std::size_t data_start = cursor.offset();
  ByteCursor bin(bytes, data_start, format == Format::be, file);
  AsciiValues ascii(cursor);
  auto value = [&](Scalar s, const char* what) { return format == Format::ascii ? ascii.next(what) : bin.read(s); };

  for (const Element& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ifaces = -1;
    if (is_vertex) {
      ix = find_property(e, {"x"}); iy = find_property(e, {"y"}); iz = find_property(e, {"z"});
      if (ix < 0 || iy < 0 || iz < 0) cursor.fail("vertex element lacks x, y or z");
      inx = find_property(e, {"nx", "normal_x"}); iny = find_property(e, {"ny", "normal_y"}); inz = find_property(e, {"nz", "normal_z"});
      if (format != Format::ascii) {
        std::size_t record = 0;
        for (const auto& p : e.properties) record += p.is_list ? 1 : scalar_size(p.type);
        if (static_cast<std::uintmax_t>(e.count) * record > bin.remaining())
          throw InputError(file, "byte " + std::to_string(bin.pos()),
                           "header announces " + std::to_string(e.count) + " vertices but only " +
                               std::to_string(bin.remaining()) + " bytes follow");
      }
      raw.positions.reserve(static_cast<std::size_t>(e.count));
      if (inx >= 0 && iny >= 0 && inz >= 0) raw.normals.reserve(static_cast<std::size_t>(e.count));
    }
    if (is_face) ifaces = find_property(e, {"vertex_indices", "vertex_index"});
    std::vector<double> scalars(e.properties.size());
    std::vector<std::int64_t> polygon;
    for (std::int64_t r = 0; r < e.count; ++r) {
      for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
        const Property& p = e.properties[pi];
        if (p.is_list) {
          const auto where = [&] { return format == Format::ascii ? "line " + std::to_string(ascii.cursor().line_number()) : "byte " + std::to_string(bin.pos()); };
          double n = value(p.count_type, "list length");
          if (!(n >= 0 && n <= 1e6)) throw InputError(file, where(), "list length " + std::to_string(n) + " is absurd");
          polygon.clear();
          for (int k = 0; k < static_cast<int>(n); ++k) {
            // A float-typed list can hold anything: only whole numbers in the index range are indices.
            const double entry = value(p.type, "list entry");
            if (!whole_int32(entry))
              throw InputError(file, where(), "list entry " + std::to_string(entry) + " is not a vertex index");
            polygon.push_back(static_cast<std::int64_t>(entry));
          }
          if (static_cast<int>(pi) == ifaces)
            fan_split(polygon, raw, file, "face " + std::to_string(r));
        } else {
          scalars[pi] = value(p.type, p.name.c_str());
        }
      }
      if (format == Format::ascii) ascii.end_record();
      if (is_vertex) {
        std::array<double, 3> p{scalars[ix], scalars[iy], scalars[iz]};
        for (double c : p)
          if (!std::isfinite(c))
            throw InputError(file, "vertex " + std::to_string(r), "coordinate is not finite");
        raw.positions.push_back(p);
        if (inx >= 0 && iny >= 0 && inz >= 0) raw.normals.push_back({scalars[inx], scalars[iny], scalars[inz]});
      }
    }
  }
  check_face_indices(raw, file);
  return raw;
}

RawGeometry read_off(const std::string& bytes, const std::string& file) {
  LineCursor cursor(bytes, file);
  std::string_view line;
  auto next_content = [&](std::string_view& out) {
    while (cursor.next(out)) {
      std::string t = trim(out);
      if (!t.empty() && t[0] != '#') return true;
    }
    return false;
  };
  if (!next_content(line)) cursor.fail("empty OFF file");
  std::string magic = trim(line);
  auto tok = split_whitespace(magic);
  const std::string kind(tok[0]);
  if (kind != "OFF" && kind != "NOFF" && kind != "COFF" && kind != "CNOFF" && kind != "NCOFF")
    cursor.fail("not an OFF file (first word is '" + kind + "')");
  const bool has_normals = kind.find('N') != std::string::npos;
  tok.erase(tok.begin());
  if (tok.empty()) {
    if (!next_content(line)) cursor.fail("OFF header has no counts");
    tok = split_whitespace(line);
  }
  if (tok.size() < 2) cursor.fail("OFF counts line needs vertex and face counts");
  const std::int64_t limit = static_cast<std::int64_t>(bytes.size() / 2);
  const std::int64_t nv = parse_count(tok[0], cursor, "vertex count", limit);
  const std::int64_t nf = parse_count(tok[1], cursor, "face count", limit);
  RawGeometry raw;
  raw.positions.reserve(static_cast<std::size_t>(nv));
  for (std::int64_t i = 0; i < nv; ++i) {
    if (!next_content(line)) cursor.fail("file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    auto v = split_whitespace(line);
    if (v.size() < (has_normals ? 6u : 3u)) cursor.fail("vertex line needs " + std::string(has_normals ? "6" : "3") + " numbers");
    raw.positions.push_back({parse_finite(v[0], cursor, "x"), parse_finite(v[1], cursor, "y"), parse_finite(v[2], cursor, "z")});
    if (has_normals)
      raw.normals.push_back({parse_finite(v[3], cursor, "nx"), parse_finite(v[4], cursor, "ny"), parse_finite(v[5], cursor, "nz")});
  }
  std::vector<std::int64_t> polygon;
  for (std::int64_t i = 0; i < nf; ++i) {
    if (!next_content(line)) cursor.fail("file ends after " + std::to_string(i) + " of " + std::to_string(nf) + " faces");
    auto f = split_whitespace(line);
    if (f.empty()) cursor.fail("empty face line");
    const std::int64_t n = parse_count(f[0], cursor, "face size", 1000000);
    if (static_cast<std::int64_t>(f.size()) < n + 1) cursor.fail("face line lists fewer indices than its size");
    polygon.clear();
    for (std::int64_t k = 0; k < n; ++k) polygon.push_back(parse_count(f[k + 1], cursor, "vertex index", INT32_MAX));
    fan_split(polygon, raw, file, "line " + std::to_string(cursor.line_number()));
  }
  check_face_indices(raw, file);
  return raw;
}

void check_face_indices(const RawGeometry& raw, const std::string& file) {
  const auto n = static_cast<std::int64_t>(raw.positions.size());
  for (std::size_t f = 0; f < raw.faces.size(); ++f)
    for (auto idx : raw.faces[f])
      if (idx < 0 || idx >= n)
        throw InputError(file, "face " + std::to_string(f),
                         "vertex index " + std::to_string(idx) + " out of range (" + std::to_string(n) + " vertices)");
}

void check_coordinates(const RawGeometry& raw, const std::string& file, const char* what) {
  for (std::size_t i = 0; i < raw.positions.size(); ++i)
    for (double v : raw.positions[i]) {
      if (!std::isfinite(v)) throw InputError(file, std::string(what) + " " + std::to_string(i), "coordinate is not finite");
      if (std::abs(v) > kMaxCoordinate) {
        char text[64];
        std::snprintf(text, sizeof text, "%g", v);
        throw InputError(file, std::string(what) + " " + std::to_string(i),
                         std::string("coordinate ") + text + " is beyond +-1e7 file units: a corrupt file or the wrong units");
      }
    }
}

}  // namespace arthro::mesh::internal
