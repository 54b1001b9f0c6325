#include "mesh/mesh_io.h"

#include <zlib.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <map>
#include <regex>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/file_name.h"
#include "common/number_text.h"
#include "common/read_file.h"
#include "mesh/internal/hash.h"
#include "mesh/internal/parse.h"
#include "mesh/internal/raw_geometry.h"

namespace arthro::mesh {

namespace internal {
RawGeometry read_with_assimp(const std::filesystem::path& path);  // assimp_reader.cpp
}

using internal::LineCursor;
using internal::RawGeometry;

namespace {

// STL stores each triangle's corners; corners at bit-identical positions are one vertex,
// numbered in the order they first appear. Found through an open-addressing table of vertex
// numbers (linear probing, kept at most half full): a million triangles' corners in a fraction of
// the time a node-based map takes.
class CornerMerger {
 public:
  explicit CornerMerger(RawGeometry& raw) : raw_(raw) {}
  /// Room for a closed mesh of `triangles` (about half as many distinct corners).
  void reserve(std::size_t triangles) {
    raw_.positions.reserve(triangles / 2 + 16);
    std::size_t capacity = 64;
    while (capacity < triangles + 16) capacity *= 2;
    if (capacity > slot_.size()) rehash(capacity);
  }
  std::int32_t add(const std::array<double, 3>& p) {
    std::array<double, 3> key = p;
    for (double& c : key) if (c == 0.0) c = 0.0;  // -0 and +0 are one position
    if (2 * (raw_.positions.size() + 1) > slot_.size()) rehash(std::max<std::size_t>(64, 2 * slot_.size()));
    const std::size_t mask = slot_.size() - 1;
    for (std::size_t i = hash(key) & mask;; i = (i + 1) & mask) {
      const std::int32_t v = slot_[i];
      if (v < 0) {
        slot_[i] = static_cast<std::int32_t>(raw_.positions.size());
        raw_.positions.push_back(key);
        return slot_[i];
      }
      if (std::memcmp(raw_.positions[static_cast<std::size_t>(v)].data(), key.data(), sizeof key) == 0) return v;
    }
  }

 private:
  static std::size_t hash(const std::array<double, 3>& k) {
    std::uint64_t h = internal::kHashSeed;
    for (const double c : k) h = internal::hash_mix(h, c);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
  void rehash(std::size_t capacity) {
    slot_.assign(capacity, -1);
    const std::size_t mask = capacity - 1;
    for (std::size_t v = 0; v < raw_.positions.size(); ++v) {
      std::size_t i = hash(raw_.positions[v]) & mask;
      while (slot_[i] >= 0) i = (i + 1) & mask;
      slot_[i] = static_cast<std::int32_t>(v);
    }
  }
  RawGeometry& raw_;
  std::vector<std::int32_t> slot_;
};

RawGeometry read_stl_binary(const std::string& bytes, const std::string& file) {
  std::uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  const std::uint64_t expected = 84ull + 50ull * n;
  if (expected != bytes.size())
    throw InputError(file, "byte 80", "binary STL header announces " + std::to_string(n) + " triangles (" +
                                          std::to_string(expected) + " bytes) but the file has " + std::to_string(bytes.size()) + " bytes");
  RawGeometry raw;
  raw.faces.reserve(n);
  CornerMerger merge(raw);
  merge.reserve(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const char* rec = bytes.data() + 84 + 50ull * t;
    std::array<std::int32_t, 3> face{};
    for (int c = 0; c < 3; ++c) {
      float xyz[3];
      std::memcpy(xyz, rec + 12 + 12 * c, 12);
      for (float v : xyz)
        if (!std::isfinite(v))
          throw InputError(file, "byte " + std::to_string(84 + 50ull * t + 12 + 12 * c), "triangle " + std::to_string(t) + " has a non-finite coordinate");
      face[static_cast<std::size_t>(c)] = merge.add({xyz[0], xyz[1], xyz[2]});
    }
    raw.faces.push_back(face);
  }
  return raw;
}

RawGeometry read_stl_ascii(const std::string& bytes, const std::string& file) {
  LineCursor cursor(bytes, file);
  RawGeometry raw;
  CornerMerger merge(raw);
  std::string_view line;
  std::vector<std::int32_t> corners;
  bool in_solid = false;
  while (cursor.next(line)) {
    auto tok = internal::split_whitespace(line);
    if (tok.empty()) continue;
    if (tok[0] == "solid") { in_solid = true; continue; }
    if (!in_solid) cursor.fail("ASCII STL must start with 'solid'");
    if (tok[0] == "vertex") {
      if (tok.size() != 4) cursor.fail("vertex line needs 3 coordinates");
      corners.push_back(merge.add({internal::parse_finite(tok[1], cursor, "x"), internal::parse_finite(tok[2], cursor, "y"),
                                   internal::parse_finite(tok[3], cursor, "z")}));
    } else if (tok[0] == "endloop") {
      if (corners.size() != 3) cursor.fail("facet has " + std::to_string(corners.size()) + " vertices, expected 3");
      raw.faces.push_back({corners[0], corners[1], corners[2]});
      corners.clear();
    } else if (tok[0] == "facet" || tok[0] == "outer" || tok[0] == "endfacet" || tok[0] == "endsolid") {
      continue;
    } else {
      cursor.fail("unexpected '" + std::string(tok[0]) + "' in ASCII STL");
    }
  }
  if (!corners.empty()) cursor.fail("file ends inside a facet (truncated?)");
  return raw;
}

RawGeometry read_stl(const std::string& bytes, const std::string& file) {
  if (bytes.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (84ull + 50ull * n == bytes.size()) return read_stl_binary(bytes, file);
  }
  // ASCII: "solid" then text with "facet". Some binary writers also start with "solid".
  const bool looks_ascii = bytes.rfind("solid", 0) == 0 && bytes.find("facet", 0) != std::string::npos &&
                           bytes.find('\0') == std::string::npos;
  if (looks_ascii) return read_stl_ascii(bytes, file);
  if (bytes.size() < 84) throw InputError(file, "byte 0", "file is " + std::to_string(bytes.size()) + " bytes: too short for a binary STL (84-byte header)");
  return read_stl_binary(bytes, file);  // reports the size mismatch
}

bool is_obj_statement(std::string_view word) {
  static const char* const kStatements[] = {"v", "vt", "vn", "vp", "f", "l", "p", "g", "o", "s", "mg", "usemtl", "mtllib", "usemap", "maplib",
                                            "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end",
                                            "con", "bevel", "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj", "ctech", "stech"};
  for (const char* s : kStatements)
    if (word == s) return true;
  return false;
}

RawGeometry read_obj(const std::string& bytes, const std::string& file) {
  LineCursor cursor(bytes, file);
  RawGeometry raw;
  std::string_view line;
  std::vector<std::int64_t> polygon;
  while (cursor.next(line)) {
    auto tok = internal::split_whitespace(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    if (tok[0] == "v") {
      if (tok.size() < 4) cursor.fail("vertex line needs 3 coordinates");
      raw.positions.push_back({internal::parse_finite(tok[1], cursor, "x"), internal::parse_finite(tok[2], cursor, "y"),
                               internal::parse_finite(tok[3], cursor, "z")});
    } else if (tok[0] == "f") {
      polygon.clear();
      for (std::size_t i = 1; i < tok.size(); ++i) {
        std::string_view ref = tok[i].substr(0, tok[i].find('/'));
        std::int64_t idx = 0;
        const bool negative = !ref.empty() && ref[0] == '-';
        idx = internal::parse_count(negative ? ref.substr(1) : ref, cursor, "vertex index", INT32_MAX);
        // OBJ indices are 1-based; negative ones count back from the last vertex.
        idx = negative ? static_cast<std::int64_t>(raw.positions.size()) - idx : idx - 1;
        if (idx < 0 || idx >= static_cast<std::int64_t>(raw.positions.size()))
          cursor.fail("face refers to vertex " + std::string(tok[i]) + " which is not defined yet");
        polygon.push_back(idx);
      }
      if (polygon.size() < 3) cursor.fail("face with fewer than 3 vertices");
      for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
        raw.faces.push_back({static_cast<std::int32_t>(polygon[0]), static_cast<std::int32_t>(polygon[k]), static_cast<std::int32_t>(polygon[k + 1])});
    } else if (!is_obj_statement(tok[0])) {
      // Statements other than v and f carry nothing a mesh needs; anything else is not OBJ.
      cursor.fail("'" + internal::printable_text(tok[0]) + "' is not an OBJ statement: is this an OBJ file?");
    }
  }
  return raw;
}

// --- VTK PolyData (.vtp) ---------------------------------------------------------------

std::string attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\b" + name + "\\s*=\\s*\"([^\"]*)\"");
  std::smatch m;
  if (std::regex_search(tag, m, re)) return m[1].str();
  return {};
}

std::string base64_decode(std::string_view text, const std::string& file) {
  static const auto table = [] {
    std::array<int, 256> t{};
    t.fill(-1);
    const char* chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(chars[i])] = i;
    return t;
  }();
  std::string out;
  out.reserve(text.size() * 3 / 4);
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=' || c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    const int v = table[static_cast<unsigned char>(c)];
    if (v < 0) throw InputError(file, "", std::string("invalid base64 character '") + c + "' in binary DataArray");
    buffer = (buffer << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((buffer >> bits) & 0xff));
    }
  }
  return out;
}

struct VtpContext {
  std::string file;
  bool uint64_header = false;
  bool zlib = false;
};

// Decodes a base64 DataArray body into the raw bytes of its values.
std::string decode_binary_array(std::string_view body, const VtpContext& ctx) {
  const std::string header_bytes_probe = base64_decode(body.substr(0, std::min<std::size_t>(body.size(), 64)), ctx.file);
  const std::size_t word = ctx.uint64_header ? 8 : 4;
  auto read_word = [&](const std::string& s, std::size_t at) -> std::uint64_t {
    if (at + word > s.size()) throw InputError(ctx.file, "", "binary DataArray header is truncated");
    if (word == 8) { std::uint64_t v; std::memcpy(&v, s.data() + at, 8); return v; }
    std::uint32_t v; std::memcpy(&v, s.data() + at, 4); return v;
  };
  if (!ctx.zlib) {
    const std::string all = base64_decode(body, ctx.file);
    const std::uint64_t n = read_word(all, 0);
    if (n > all.size() - word) throw InputError(ctx.file, "", "binary DataArray announces " + std::to_string(n) + " bytes but holds " + std::to_string(all.size() - word));
    return all.substr(word, n);
  }
  // zlib: the header [blocks, block size, last block size, compressed sizes...] is base64
  // encoded on its own, then the blocks follow as one base64 stream.
  (void)header_bytes_probe;
  const std::string first = base64_decode(body.substr(0, std::min<std::size_t>(body.size(), 4 * ((3 * word + 2) / 3 + 1))), ctx.file);
  const std::uint64_t blocks = read_word(first, 0);
  if (blocks > 1u << 24) throw InputError(ctx.file, "", "compressed DataArray announces " + std::to_string(blocks) + " blocks");
  const std::size_t header_size = word * (3 + blocks);
  const std::size_t header_chars = ((header_size + 2) / 3) * 4;
  if (header_chars > body.size()) throw InputError(ctx.file, "", "compressed DataArray header is truncated");
  const std::string header = base64_decode(body.substr(0, header_chars), ctx.file);
  const std::uint64_t block_size = read_word(header, word);
  const std::uint64_t last_size = read_word(header, 2 * word);
  const std::string data = base64_decode(body.substr(header_chars), ctx.file);
  std::string out;
  std::size_t at = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t csize = read_word(header, (3 + b) * word);
    const std::uint64_t usize = (b + 1 == blocks && last_size != 0) ? last_size : block_size;
    if (at + csize > data.size() || usize > (1ull << 32)) throw InputError(ctx.file, "", "compressed DataArray block " + std::to_string(b) + " is truncated");
    // Deflate expands at most 1032:1: a larger announced size is refused before allocating it.
    if (usize > 1032 * csize + 64)
      throw InputError(ctx.file, "", "compressed DataArray block " + std::to_string(b) + " announces " + std::to_string(usize) + " bytes from " +
                                         std::to_string(csize) + " compressed: more than deflate can produce");
    check_input_bytes(out.size() + usize, ctx.file, "the inflated DataArray");
    std::string plain(usize, '\0');
    uLongf dest = static_cast<uLongf>(usize);
    if (uncompress(reinterpret_cast<Bytef*>(plain.data()), &dest, reinterpret_cast<const Bytef*>(data.data() + at), static_cast<uLong>(csize)) != Z_OK || dest != usize)
      throw InputError(ctx.file, "", "compressed DataArray block " + std::to_string(b) + " does not inflate");
    out += plain;
    at += csize;
  }
  return out;
}

std::vector<double> read_data_array(const std::string& tag, std::string_view body, const VtpContext& ctx, int line) {
  const std::string format = attribute(tag, "format");
  const std::string type = attribute(tag, "type");
  std::vector<double> values;
  const std::string where = "line " + std::to_string(line);
  if (format == "ascii") {
    LineCursor cursor(body, ctx.file);
    std::string_view l;
    while (cursor.next(l))
      for (auto t : internal::split_whitespace(l)) {
        try {
          values.push_back(internal::parse_finite(t, cursor, "DataArray value"));
        } catch (const InputError&) {
          throw InputError(ctx.file, where, "DataArray value '" + std::string(t) + "' is not a finite number");
        }
      }
    return values;
  }
  if (format != "binary") throw InputError(ctx.file, where, "DataArray format '" + format + "' is not supported (ascii or binary; re-save without appended data)");
  const std::string bytes = decode_binary_array(internal::trim(body), ctx);
  auto decode = [&](std::size_t size, auto convert) {
    if (bytes.size() % size != 0) throw InputError(ctx.file, where, "binary DataArray of " + type + " has " + std::to_string(bytes.size()) + " bytes");
    for (std::size_t i = 0; i < bytes.size(); i += size) values.push_back(convert(bytes.data() + i));
  };
  if (type == "Float32") decode(4, [](const char* p) { float v; std::memcpy(&v, p, 4); return static_cast<double>(v); });
  else if (type == "Float64") decode(8, [](const char* p) { double v; std::memcpy(&v, p, 8); return v; });
  else if (type == "Int32") decode(4, [](const char* p) { std::int32_t v; std::memcpy(&v, p, 4); return static_cast<double>(v); });
  else if (type == "Int64") decode(8, [](const char* p) { std::int64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); });
  else if (type == "UInt32") decode(4, [](const char* p) { std::uint32_t v; std::memcpy(&v, p, 4); return static_cast<double>(v); });
  else if (type == "UInt64") decode(8, [](const char* p) { std::uint64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); });
  else throw InputError(ctx.file, where, "DataArray type '" + type + "' is not supported");
  for (double v : values)
    if (!std::isfinite(v)) throw InputError(ctx.file, where, "DataArray holds a non-finite value");
  return values;
}

RawGeometry read_vtp(const std::string& bytes, const std::string& file) {
  VtpContext ctx{file, false, false};
  const std::size_t vtk = bytes.find("<VTKFile");
  if (vtk == std::string::npos) throw InputError(file, "line 1", "not a VTK XML file (no <VTKFile>)");
  const std::string root = bytes.substr(vtk, bytes.find('>', vtk) - vtk);
  if (attribute(root, "type") != "PolyData") throw InputError(file, "", "VTK file type is '" + attribute(root, "type") + "', expected PolyData");
  if (attribute(root, "byte_order") == "BigEndian") throw InputError(file, "", "big-endian VTK files are not supported");
  ctx.uint64_header = attribute(root, "header_type") == "UInt64";
  ctx.zlib = attribute(root, "compressor").find("ZLib") != std::string::npos;
  auto line_of = [&](std::size_t pos) { return 1 + static_cast<int>(std::count(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(pos), '\n')); };

  // The sections we need: Points (one DataArray) and Polys (connectivity and offsets).
  auto section = [&](const char* name, std::size_t& begin, std::size_t& end) {
    begin = bytes.find(std::string("<") + name + ">");
    if (begin == std::string::npos) begin = bytes.find(std::string("<") + name + " ");
    end = begin == std::string::npos ? std::string::npos : bytes.find(std::string("</") + name + ">", begin);
    return begin != std::string::npos && end != std::string::npos;
  };
  auto arrays_in = [&](std::size_t begin, std::size_t end) {
    std::vector<std::pair<std::string, std::vector<double>>> out;
    std::size_t pos = begin;
    while (true) {
      const std::size_t open = bytes.find("<DataArray", pos);
      if (open == std::string::npos || open >= end) break;
      const std::size_t close_tag = bytes.find('>', open);
      const std::size_t close = bytes.find("</DataArray>", close_tag);
      if (close_tag == std::string::npos || close == std::string::npos) throw InputError(file, "line " + std::to_string(line_of(open)), "unterminated DataArray (truncated?)");
      const std::string tag = bytes.substr(open, close_tag - open);
      std::string name = attribute(tag, "Name");
      out.emplace_back(name, read_data_array(tag, std::string_view(bytes).substr(close_tag + 1, close - close_tag - 1), ctx, line_of(open)));
      pos = close;
    }
    return out;
  };
  std::size_t pb, pe, qb, qe;
  if (!section("Points", pb, pe)) throw InputError(file, "", "no <Points> section");
  if (!section("Polys", qb, qe)) throw InputError(file, "", "no <Polys> section: a point set or lines, not a surface");
  auto points = arrays_in(pb, pe);
  if (points.empty() || points[0].second.size() % 3 != 0) throw InputError(file, "line " + std::to_string(line_of(pb)), "Points DataArray is not a list of 3-vectors");
  const std::vector<double>* connectivity = nullptr;
  const std::vector<double>* offsets = nullptr;
  auto polys = arrays_in(qb, qe);
  for (const auto& [name, values] : polys) {
    if (name == "connectivity") connectivity = &values;
    if (name == "offsets") offsets = &values;
  }
  if (!connectivity || !offsets) throw InputError(file, "line " + std::to_string(line_of(qb)), "Polys needs connectivity and offsets arrays");

  RawGeometry raw;
  const auto& p = points[0].second;
  for (std::size_t i = 0; i + 2 < p.size(); i += 3) raw.positions.push_back({p[i], p[i + 1], p[i + 2]});
  // Connectivity entries arrive as numbers of any type: each must be a whole vertex index.
  auto vertex_index = [&](std::size_t k) {
    const double v = (*connectivity)[k];
    if (!(internal::whole_int32(v) && v >= 0))
      throw InputError(file, "line " + std::to_string(line_of(qb)), "Polys connectivity entry " + std::to_string(k) + " = " + number_text(v) + " is not a vertex index");
    return static_cast<std::int32_t>(v);
  };
  std::size_t start = 0;
  for (std::size_t f = 0; f < offsets->size(); ++f) {
    const double end_value = (*offsets)[f];
    if (end_value < static_cast<double>(start) || end_value > static_cast<double>(connectivity->size()))
      throw InputError(file, "line " + std::to_string(line_of(qb)), "Polys offset " + std::to_string(f) + " = " + std::to_string(end_value) + " is out of order or past the connectivity");
    const auto end = static_cast<std::size_t>(end_value);
    if (end - start < 3) throw InputError(file, "line " + std::to_string(line_of(qb)), "polygon " + std::to_string(f) + " has fewer than 3 vertices");
    for (std::size_t k = start + 1; k + 1 < end; ++k) raw.faces.push_back({vertex_index(start), vertex_index(k), vertex_index(k + 1)});
    start = end;
  }
  internal::check_face_indices(raw, file);
  return raw;
}

}  // namespace

namespace {

bool parsed_here(const std::string& ext) { return ext == "stl" || ext == "ply" || ext == "obj" || ext == "off" || ext == "vtp"; }

TriMesh to_mesh(const RawGeometry& raw, const std::string& file, LengthUnit unit, bool allow_no_faces) {
  if (raw.faces.empty() && !allow_no_faces) throw InputError(file, "", "mesh has no faces");
  if (raw.positions.empty()) throw InputError(file, "", "file has no vertices");
  internal::check_coordinates(raw, file, "vertex");
  const double scale = metres_per(unit);
  TriMesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(raw.positions.size()), 3);
  for (std::size_t i = 0; i < raw.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) mesh.V(static_cast<Eigen::Index>(i), k) = raw.positions[i][static_cast<std::size_t>(k)] * scale;
  mesh.F.resize(static_cast<Eigen::Index>(raw.faces.size()), 3);
  for (std::size_t f = 0; f < raw.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(f), k) = raw.faces[f][static_cast<std::size_t>(k)];
  return mesh;
}

// A 3MF package's length unit in metres: the `unit` attribute of the model part's <model>
// element (3MF core specification: micron, millimeter (the default), centimeter, inch, foot,
// meter). The package is a zip; the model part is 3D/3dmodel.model (or the first other
// 3D/*.model), stored or deflated. InputError naming the file for a package that is not one.
double three_mf_metres_per_unit(const std::string& zip, const std::string& file) {
  auto u16 = [&](std::size_t at) {
    if (at + 2 > zip.size()) throw InputError(file, "", "3MF package is truncated (a zip record runs past the end)");
    return static_cast<std::uint32_t>(static_cast<unsigned char>(zip[at])) | static_cast<std::uint32_t>(static_cast<unsigned char>(zip[at + 1])) << 8;
  };
  auto u32 = [&](std::size_t at) { return u16(at) | u16(at + 2) << 16; };
  // End of central directory: the last signature within the final 64 KiB + 22 bytes.
  std::size_t end = std::string::npos;
  for (std::size_t i = zip.size() >= 22 ? zip.size() - 22 : 0; zip.size() >= 22; --i) {
    if (u32(i) == 0x06054b50) {
      end = i;
      break;
    }
    if (i == 0 || zip.size() - i > 65557) break;
  }
  if (end == std::string::npos) throw InputError(file, "", "not a 3MF package: no zip central directory");
  const std::uint32_t entries = u16(end + 10);
  std::size_t at = u32(end + 16);
  std::size_t local = std::string::npos, compressed = 0;
  int method = -1;
  for (std::uint32_t e = 0; e < entries; ++e) {
    if (u32(at) != 0x02014b50) throw InputError(file, "", "3MF package: broken zip central directory");
    const std::size_t name_length = u16(at + 28);
    if (at + 46 + name_length > zip.size()) throw InputError(file, "", "3MF package is truncated (a zip record runs past the end)");
    const std::string name = zip.substr(at + 46, name_length);
    const bool main = name == "3D/3dmodel.model";
    if (main || (local == std::string::npos && name.rfind("3D/", 0) == 0 && name.size() > 6 && name.substr(name.size() - 6) == ".model")) {
      method = static_cast<int>(u16(at + 10));
      compressed = u32(at + 20);
      local = u32(at + 42);
      if (main) break;
    }
    at += 46 + name_length + u16(at + 30) + u16(at + 32);
  }
  if (local == std::string::npos) throw InputError(file, "", "3MF package has no 3D/*.model part");
  if (u32(local) != 0x04034b50) throw InputError(file, "", "3MF package: broken zip entry for the model part");
  const std::size_t data = local + 30 + u16(local + 26) + u16(local + 28);
  if (data + compressed > zip.size()) throw InputError(file, "", "3MF package is truncated (the model part runs past the end)");
  // The <model> element opens the part: its first 64 KiB hold it.
  std::string head;
  if (method == 0) {
    head = zip.substr(data, std::min<std::size_t>(compressed, 65536));
  } else if (method == 8) {
    z_stream zs{};
    if (inflateInit2(&zs, -15) != Z_OK) throw ProcessError("zlib inflateInit2 failed");
    head.resize(65536);
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(zip.data() + data));
    zs.avail_in = static_cast<uInt>(compressed);
    zs.next_out = reinterpret_cast<Bytef*>(head.data());
    zs.avail_out = static_cast<uInt>(head.size());
    const int rc = inflate(&zs, Z_SYNC_FLUSH);
    head.resize(zs.total_out);
    inflateEnd(&zs);
    if (rc != Z_OK && rc != Z_STREAM_END) throw InputError(file, "", "3MF package: the model part does not inflate (zlib error " + std::to_string(rc) + ")");
  } else {
    throw InputError(file, "", "3MF package: the model part uses zip method " + std::to_string(method) + " (expected stored or deflated)");
  }
  const std::size_t tag = head.find("<model");
  if (tag == std::string::npos) throw InputError(file, "", "3MF package: the model part has no <model> element");
  const std::string element = head.substr(tag, head.find('>', tag) - tag);
  static const std::regex unit_attribute(R"re(\sunit\s*=\s*["']([^"']*)["'])re");
  std::smatch match;
  if (!std::regex_search(element, match, unit_attribute)) return 1e-3;  // the specification's default
  static const std::map<std::string, double> units{{"micron", 1e-6}, {"millimeter", 1e-3}, {"centimeter", 1e-2},
                                                   {"inch", 0.0254},  {"foot", 0.3048},    {"meter", 1.0}};
  const auto it = units.find(match[1].str());
  if (it == units.end())
    throw InputError(file, "", "3MF model unit '" + match[1].str() + "' is not one of micron, millimeter, centimeter, inch, foot, meter");
  return it->second;
}

}  // namespace

TriMesh read_mesh_bytes(const std::string& bytes, const std::string& file, LengthUnit unit, bool allow_no_faces) {
  const std::string ext = lower_extension(file);
  if (!parsed_here(ext)) throw InputError(file, "", "unknown mesh format '." + ext + "' for reading from memory (expected stl, ply, obj, off, vtp)");
  if (bytes.empty()) throw InputError(file, "", "file is empty");
  RawGeometry raw;
  if (ext == "stl") raw = read_stl(bytes, file);
  else if (ext == "ply") raw = internal::read_ply(bytes, file);
  else if (ext == "obj") raw = read_obj(bytes, file);
  else if (ext == "off") raw = internal::read_off(bytes, file);
  else raw = read_vtp(bytes, file);
  return to_mesh(raw, file, unit, allow_no_faces);
}

TriMesh read_mesh(const std::filesystem::path& path, LengthUnit unit, bool allow_no_faces) {
  const std::string file = path.string();
  const std::string ext = lower_extension(path);
  if (parsed_here(ext)) return read_mesh_bytes(internal::read_file_bytes(path), file, unit, allow_no_faces);
  if (ext == "3mf") {
    // A 3MF package says its unit itself; `unit` does not apply.
    const double metres = three_mf_metres_per_unit(internal::read_file_bytes(path), file);
    RawGeometry raw = internal::read_with_assimp(path);
    for (auto& p : raw.positions)
      for (double& c : p) c *= metres;
    return to_mesh(raw, file, LengthUnit::m, allow_no_faces);
  }
  if (ext == "dae" || ext == "fbx" || ext == "x" || ext == "gltf" || ext == "glb" || ext == "3ds") {
    internal::read_file_bytes(path);  // same checks for existence, emptiness, size
    return to_mesh(internal::read_with_assimp(path), file, unit, allow_no_faces);
  }
  throw InputError(file, "", "unknown mesh format '." + ext + "' (expected stl, ply, obj, off, vtp, dae, fbx, x, gltf, glb, 3ds, 3mf)");
}

namespace {

Eigen::Vector3d face_normal(const TriMesh& m, Eigen::Index f) {
  const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
  Eigen::Vector3d n = (b - a).cross(c - a);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

}  // namespace

void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, const MeshWriteOptions& options) {
  const std::string ext = lower_extension(path);
  const double inv = 1.0 / metres_per(options.unit);
  if (ext == "stl" && !options.ascii_stl) {
    write_file_atomic(path, [&](std::ostream& out) {
      char header[80] = {};
      std::memcpy(header, options.header.data(), std::min<std::size_t>(options.header.size(), 80));
      out.write(header, 80);
      const auto n = static_cast<std::uint32_t>(mesh.num_faces());
      out.write(reinterpret_cast<const char*>(&n), 4);
      // 50-byte records (normal, three corners, no attribute bytes), written 20 000 at a time.
      std::vector<char> chunk;
      chunk.reserve(50 * 20000);
      for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
        float rec[12];
        const Eigen::Vector3d nrm = face_normal(mesh, f);
        for (int k = 0; k < 3; ++k) rec[k] = static_cast<float>(nrm[k]);
        for (int c = 0; c < 3; ++c)
          for (int k = 0; k < 3; ++k) rec[3 + 3 * c + k] = static_cast<float>(mesh.V(mesh.F(f, c), k) * inv);
        const char* bytes = reinterpret_cast<const char*>(rec);
        chunk.insert(chunk.end(), bytes, bytes + 48);
        chunk.insert(chunk.end(), 2, '\0');
        if (chunk.size() == 50 * 20000 || f + 1 == mesh.num_faces()) {
          out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
          chunk.clear();
        }
      }
    });
  } else if (ext == "stl") {
    write_file_atomic(path, [&](std::ostream& out) {
      out << std::setprecision(9) << "solid " << options.header << '\n';
      for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
        const Eigen::Vector3d nrm = face_normal(mesh, f);
        out << "  facet normal " << nrm[0] << ' ' << nrm[1] << ' ' << nrm[2] << "\n    outer loop\n";
        for (int c = 0; c < 3; ++c)
          out << "      vertex " << mesh.V(mesh.F(f, c), 0) * inv << ' ' << mesh.V(mesh.F(f, c), 1) * inv << ' ' << mesh.V(mesh.F(f, c), 2) * inv << '\n';
        out << "    endloop\n  endfacet\n";
      }
      out << "endsolid " << options.header << '\n';
    });
  } else if (ext == "ply") {
    write_file_atomic(path, [&](std::ostream& out) {
      out << "ply\nformat binary_little_endian 1.0\ncomment " << options.header << ", unit " << to_string(options.unit)
          << "\nelement vertex " << mesh.num_vertices() << "\nproperty double x\nproperty double y\nproperty double z\nelement face "
          << mesh.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
      for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
        const double p[3] = {mesh.V(v, 0) * inv, mesh.V(v, 1) * inv, mesh.V(v, 2) * inv};
        out.write(reinterpret_cast<const char*>(p), sizeof p);
      }
      for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
        const unsigned char three = 3;
        const std::int32_t idx[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
        out.write(reinterpret_cast<const char*>(&three), 1);
        out.write(reinterpret_cast<const char*>(idx), sizeof idx);
      }
    });
  } else if (ext == "obj" || ext == "off") {
    write_file_atomic(path, [&](std::ostream& out) {
      out << std::setprecision(10);
      if (ext == "off") out << "OFF\n" << mesh.num_vertices() << ' ' << mesh.num_faces() << " 0\n";
      else out << "# " << options.header << ", unit " << to_string(options.unit) << '\n';
      for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v)
        out << (ext == "obj" ? "v " : "") << mesh.V(v, 0) * inv << ' ' << mesh.V(v, 1) * inv << ' ' << mesh.V(v, 2) * inv << '\n';
      for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
        if (ext == "obj") out << "f " << mesh.F(f, 0) + 1 << ' ' << mesh.F(f, 1) + 1 << ' ' << mesh.F(f, 2) + 1 << '\n';
        else out << "3 " << mesh.F(f, 0) << ' ' << mesh.F(f, 1) << ' ' << mesh.F(f, 2) << '\n';
      }
    });
  } else {
    throw InputError(path.string(), "", "cannot write meshes as '." + ext + "' (use .stl, .ply, .obj or .off)");
  }
}

}  // namespace arthro::mesh
