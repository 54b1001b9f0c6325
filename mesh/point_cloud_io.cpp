#include "mesh/point_cloud_io.h"

#include <cmath>
#include <cstring>
#include <iomanip>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/file_name.h"
#include "common/read_file.h"
#include "mesh/internal/parse.h"
#include "mesh/internal/raw_geometry.h"

namespace arthro::mesh {

using internal::LineCursor;
using internal::RawGeometry;

namespace {

RawGeometry read_xyz(const std::string& bytes, const std::string& file) {
  LineCursor cursor(bytes, file);
  RawGeometry raw;
  std::string_view line;
  std::size_t columns = 0;
  std::string normalised;
  while (cursor.next(line)) {
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    normalised.assign(line);
    for (char& c : normalised) if (c == ',' || c == ';') c = ' ';
    auto tok = internal::split_whitespace(normalised);
    if (tok.empty()) continue;
    if (columns == 0) {
      columns = tok.size();
      if (columns < 3) cursor.fail("expected 'x y z [nx ny nz]', got " + std::to_string(columns) + " column(s)");
    } else if (tok.size() != columns) {
      cursor.fail("expected " + std::to_string(columns) + " columns like the first point, got " + std::to_string(tok.size()));
    }
    raw.positions.push_back({internal::parse_finite(tok[0], cursor, "x"), internal::parse_finite(tok[1], cursor, "y"),
                             internal::parse_finite(tok[2], cursor, "z")});
    if (columns >= 6)
      raw.normals.push_back({internal::parse_finite(tok[3], cursor, "nx"), internal::parse_finite(tok[4], cursor, "ny"),
                             internal::parse_finite(tok[5], cursor, "nz")});
  }
  if (raw.positions.empty()) throw InputError(file, "", "no points in file");
  return raw;
}

// LZF decompression as PCD's binary_compressed uses it; every step bounds-checked.
std::string lzf_decompress(const char* in, std::size_t in_size, std::size_t out_size, const std::string& file) {
  std::string out(out_size, '\0');
  std::size_t ip = 0, op = 0;
  auto corrupt = [&]() { throw InputError(file, "byte " + std::to_string(ip), "corrupt LZF data in binary_compressed PCD"); };
  while (ip < in_size) {
    unsigned ctrl = static_cast<unsigned char>(in[ip++]);
    if (ctrl < 32) {
      std::size_t len = ctrl + 1;
      if (ip + len > in_size || op + len > out_size) corrupt();
      std::memcpy(&out[op], in + ip, len);
      ip += len;
      op += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size) corrupt();
        len += static_cast<unsigned char>(in[ip++]);
      }
      if (ip >= in_size) corrupt();
      const std::size_t back = ((ctrl & 0x1f) << 8) + static_cast<unsigned char>(in[ip++]) + 1;
      len += 2;
      if (back > op || op + len > out_size) corrupt();
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];
    }
  }
  if (op != out_size) corrupt();
  return out;
}

RawGeometry read_pcd(const std::string& bytes, const std::string& file, Progress& progress) {
  LineCursor cursor(bytes, file);
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  std::int64_t points = -1, width = -1, height = 1;
  std::string data;
  std::string_view line;
  const auto limit = static_cast<std::int64_t>(bytes.size());
  while (cursor.next(line)) {
    auto tok = internal::split_whitespace(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string key(tok[0]);
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (tok.size() < 2) cursor.fail("header key " + key + " has no value");
    if (key == "FIELDS") {
      for (std::size_t i = 1; i < tok.size(); ++i) fields.emplace_back(tok[i]);
    } else if (key == "SIZE") {
      for (std::size_t i = 1; i < tok.size(); ++i) sizes.push_back(static_cast<int>(internal::parse_count(tok[i], cursor, "SIZE", 8)));
    } else if (key == "TYPE") {
      for (std::size_t i = 1; i < tok.size(); ++i) {
        if (tok[i].size() != 1 || std::string("FUI").find(tok[i][0]) == std::string::npos)
          cursor.fail("TYPE must be F, U or I, got '" + std::string(tok[i]) + "'");
        types.push_back(tok[i][0]);
      }
    } else if (key == "COUNT") {
      for (std::size_t i = 1; i < tok.size(); ++i) {
        counts.push_back(static_cast<int>(internal::parse_count(tok[i], cursor, "COUNT", 100000)));
        if (counts.back() == 0) cursor.fail("COUNT must be at least 1 for every field");
      }
    } else if (key == "WIDTH") {
      width = internal::parse_count(tok[1], cursor, "WIDTH", limit);
    } else if (key == "HEIGHT") {
      height = internal::parse_count(tok[1], cursor, "HEIGHT", limit);
    } else if (key == "POINTS") {
      points = internal::parse_count(tok[1], cursor, "POINTS", limit);
    } else if (key == "DATA") {
      data = std::string(tok[1]);
      break;
    } else {
      cursor.fail("unknown PCD header key '" + key + "'");
    }
  }
  if (data.empty()) cursor.fail("header has no DATA line");
  if (fields.empty()) cursor.fail("header has no FIELDS");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    cursor.fail("FIELDS, SIZE, TYPE and COUNT have different lengths");
  if (points < 0 && width < 0) cursor.fail("header has neither POINTS nor WIDTH: the number of points is unknown");
  if (points < 0) points = width * height;
  if (width >= 0 && width * height != points)
    cursor.fail("WIDTH x HEIGHT = " + std::to_string(width * height) + " but POINTS = " + std::to_string(points));
  auto index_of = [&](const char* name) {
    for (std::size_t i = 0; i < fields.size(); ++i) if (fields[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int ix = index_of("x"), iy = index_of("y"), iz = index_of("z");
  const int inx = index_of("normal_x"), iny = index_of("normal_y"), inz = index_of("normal_z");
  if (ix < 0 || iy < 0 || iz < 0) cursor.fail("FIELDS lack x, y or z");
  const bool with_normals = inx >= 0 && iny >= 0 && inz >= 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const int s = sizes[i];
    const bool ok = types[i] == 'F' ? (s == 4 || s == 8) : (s == 1 || s == 2 || s == 4 || s == 8);
    if (!ok) cursor.fail("field " + fields[i] + " has unsupported SIZE " + std::to_string(s) + " for TYPE " + types[i]);
  }

  // Offset of each field within a binary record, and the record size.
  std::vector<std::size_t> offset(fields.size());
  std::size_t record = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    offset[i] = record;
    record += static_cast<std::size_t>(sizes[i]) * static_cast<std::size_t>(counts[i]);
  }
  auto decode = [&](const char* p, std::size_t field) -> double {
    const int s = sizes[field];
    const char t = types[field];
    if (t == 'F') {
      if (s == 4) { float v; std::memcpy(&v, p, 4); return v; }
      double v; std::memcpy(&v, p, 8); return v;
    }
    if (t == 'U') {
      if (s == 1) return static_cast<unsigned char>(*p);
      if (s == 2) { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
      if (s == 4) { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
      std::uint64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v);
    }
    if (s == 1) return static_cast<signed char>(*p);
    if (s == 2) { std::int16_t v; std::memcpy(&v, p, 2); return v; }
    if (s == 4) { std::int32_t v; std::memcpy(&v, p, 4); return v; }
    std::int64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v);
  };

  RawGeometry raw;
  std::int64_t dropped = 0;
  auto add_point = [&](double x, double y, double z, double nx, double ny, double nz) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) { ++dropped; return; }
    raw.positions.push_back({x, y, z});
    if (with_normals) raw.normals.push_back({nx, ny, nz});
  };

  const std::size_t n = static_cast<std::size_t>(points);
  const std::size_t data_start = cursor.offset();
  if (data == "ascii") {
    // Columns in an ASCII record: each field expands to COUNT columns.
    std::vector<std::size_t> column(fields.size());
    std::size_t columns = 0;
    for (std::size_t i = 0; i < fields.size(); ++i) { column[i] = columns; columns += static_cast<std::size_t>(counts[i]); }
    auto value = [&](const std::vector<std::string_view>& tok, int field) -> double {
      if (field < 0) return 0.0;
      std::string_view t = tok[column[static_cast<std::size_t>(field)]];
      if (t == "nan" || t == "NaN" || t == "NAN") return std::nan("");
      return internal::parse_finite(t, cursor, fields[static_cast<std::size_t>(field)].c_str());
    };
    raw.positions.reserve(n);
    std::size_t read = 0;
    while (read < n && cursor.next(line)) {
      auto tok = internal::split_whitespace(line);
      if (tok.empty()) continue;
      if (tok.size() != columns) cursor.fail("expected " + std::to_string(columns) + " values, got " + std::to_string(tok.size()));
      add_point(value(tok, ix), value(tok, iy), value(tok, iz), value(tok, inx), value(tok, iny), value(tok, inz));
      ++read;
    }
    if (read < n) cursor.fail("file ends after " + std::to_string(read) + " of " + std::to_string(n) + " points");
  } else if (data == "binary") {
    if (n * record > bytes.size() - data_start)
      throw InputError(file, "byte " + std::to_string(data_start),
                       "POINTS = " + std::to_string(n) + " needs " + std::to_string(n * record) + " bytes, only " +
                           std::to_string(bytes.size() - data_start) + " follow (truncated?)");
    raw.positions.reserve(n);
    for (std::size_t r = 0; r < n; ++r) {
      const char* rec = bytes.data() + data_start + r * record;
      auto get = [&](int f) { return f < 0 ? 0.0 : decode(rec + offset[static_cast<std::size_t>(f)], static_cast<std::size_t>(f)); };
      add_point(get(ix), get(iy), get(iz), get(inx), get(iny), get(inz));
    }
  } else if (data == "binary_compressed") {
    if (bytes.size() - data_start < 8) throw InputError(file, "byte " + std::to_string(data_start), "binary_compressed data ends before its sizes");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, bytes.data() + data_start, 4);
    std::memcpy(&uncompressed, bytes.data() + data_start + 4, 4);
    if (compressed > bytes.size() - data_start - 8)
      throw InputError(file, "byte " + std::to_string(data_start), "compressed size " + std::to_string(compressed) + " exceeds the file (truncated?)");
    // LZF expands at most about 88:1 (a 3-byte back-reference copies 264 bytes): a larger
    // announced size is refused before it is allocated.
    if (uncompressed > 90ull * compressed + 64)
      throw InputError(file, "byte " + std::to_string(data_start + 4),
                       "uncompressed size " + std::to_string(uncompressed) + " is more than LZF can make of " + std::to_string(compressed) + " bytes");
    check_input_bytes(uncompressed, file, "the decompressed PCD data");
    if (uncompressed != n * record)
      throw InputError(file, "byte " + std::to_string(data_start + 4),
                       "uncompressed size " + std::to_string(uncompressed) + " does not match POINTS x record size = " + std::to_string(n * record));
    const std::string plain = lzf_decompress(bytes.data() + data_start + 8, compressed, uncompressed, file);
    // Compressed PCD stores fields column by column: all x, then all y, ...
    std::vector<std::size_t> column_start(fields.size());
    for (std::size_t i = 0; i < fields.size(); ++i) column_start[i] = offset[i] * n;
    raw.positions.reserve(n);
    for (std::size_t r = 0; r < n; ++r) {
      auto get = [&](int f) {
        if (f < 0) return 0.0;
        const auto fi = static_cast<std::size_t>(f);
        return decode(plain.data() + column_start[fi] + r * static_cast<std::size_t>(sizes[fi]) * static_cast<std::size_t>(counts[fi]), fi);
      };
      add_point(get(ix), get(iy), get(iz), get(inx), get(iny), get(inz));
    }
  } else {
    cursor.fail("unknown DATA kind '" + data + "'");
  }
  if (dropped > 0)
    progress.warn(file + ": dropped " + std::to_string(dropped) + " NaN points (PCD marks missing returns as NaN)");
  if (raw.positions.empty()) throw InputError(file, "", "no valid points in file");
  return raw;
}

// IGES: fixed 80-column records; column 73 is the section letter. Point entities (type 116) in
// the parameter section read "116,x,y,z,ptr;".
RawGeometry read_iges(const std::string& bytes, const std::string& file) {
  LineCursor cursor(bytes, file);
  std::string_view line;
  std::string global, parameters;
  std::vector<int> parameter_line;  // line number where each parameter character came from
  bool any_section = false;
  while (cursor.next(line)) {
    if (line.empty()) continue;
    if (line.size() < 73) cursor.fail("IGES records are 80 columns with the section letter in column 73; this line has " + std::to_string(line.size()));
    const char section = line[72];
    any_section = true;
    if (section == 'G') {
      global.append(line.substr(0, 72));
    } else if (section == 'P') {
      std::string_view data = line.substr(0, 64);
      parameters.append(data);
      parameter_line.insert(parameter_line.end(), data.size(), cursor.line_number());
    } else if (section != 'S' && section != 'D' && section != 'T' && section != 'F') {
      cursor.fail(std::string("unknown IGES section letter '") + section + "' in column 73");
    }
  }
  if (!any_section) throw InputError(file, "", "not an IGES file");
  // Delimiters: global section may redefine them as "1Hx" Hollerith strings.
  char pdelim = ',', rdelim = ';';
  if (global.size() >= 3 && global[0] == '1' && global[1] == 'H') pdelim = global[2];
  {
    const std::size_t second = global.find(pdelim, 3);
    if (second != std::string::npos && second + 3 < global.size() && global[second + 1] == '1' && global[second + 2] == 'H')
      rdelim = global[second + 3];
  }
  RawGeometry raw;
  std::size_t start = 0;
  while (start < parameters.size()) {
    std::size_t end = parameters.find(rdelim, start);
    if (end == std::string::npos) break;
    std::string record = parameters.substr(start, end - start);
    const int record_line = parameter_line[start];
    start = end + 1;
    std::vector<std::string> fields;
    std::size_t f0 = 0;
    while (true) {
      std::size_t f1 = record.find(pdelim, f0);
      fields.push_back(internal::trim(record.substr(f0, f1 == std::string::npos ? std::string::npos : f1 - f0)));
      if (f1 == std::string::npos) break;
      f0 = f1 + 1;
    }
    if (fields.empty() || fields[0] != "116") continue;
    if (fields.size() < 4) throw InputError(file, "line " + std::to_string(record_line), "point entity 116 needs x, y and z");
    LineCursor at(record, file);
    std::string_view dummy;
    at.next(dummy);
    std::array<double, 3> p{};
    for (int k = 0; k < 3; ++k) {
      std::string number = fields[static_cast<std::size_t>(k + 1)];
      for (char& c : number) if (c == 'D' || c == 'd') c = 'e';  // FORTRAN double exponent
      try {
        p[static_cast<std::size_t>(k)] = internal::parse_finite(number, at, "coordinate");
      } catch (const InputError&) {
        throw InputError(file, "line " + std::to_string(record_line), "point entity coordinate '" + fields[static_cast<std::size_t>(k + 1)] + "' is not a finite number");
      }
    }
    raw.positions.push_back(p);
  }
  if (raw.positions.empty()) throw InputError(file, "", "IGES file holds no point entities (type 116)");
  return raw;
}

}  // namespace

void warn_if_unit_looks_wrong(const Eigen::MatrixX3d& points_m, LengthUnit read_as, const std::string& file,
                              Progress& progress) {
  if (points_m.rows() < 2) return;
  const double diagonal_file = (points_m.colwise().maxCoeff() - points_m.colwise().minCoeff()).norm() / metres_per(read_as);
  const LengthUnit likely = likely_unit_for_bone_extent(diagonal_file);
  if (likely != read_as && read_as != LengthUnit::in) {
    std::ostringstream msg;
    msg << file << ": extent is " << std::setprecision(3) << diagonal_file << " " << to_string(read_as)
        << " across; a bone that size is more likely in " << to_string(likely) << " (pass --units "
        << to_string(likely) << " if so)";
    progress.warn(msg.str());
  }
}

PointCloud read_point_cloud(const std::filesystem::path& path, LengthUnit unit, Progress& progress) {
  return read_point_cloud_bytes(internal::read_file_bytes(path), path.string(), unit, progress);
}

PointCloud read_point_cloud_bytes(const std::string& bytes, const std::string& file, LengthUnit unit, Progress& progress) {
  const std::string ext = lower_extension(file);
  if (bytes.empty()) throw InputError(file, "", "file is empty");
  RawGeometry raw;
  if (ext == "xyz" || ext == "txt" || ext == "asc" || ext == "pts") raw = read_xyz(bytes, file);
  else if (ext == "ply") raw = internal::read_ply(bytes, file);
  else if (ext == "pcd") raw = read_pcd(bytes, file, progress);
  else if (ext == "off") raw = internal::read_off(bytes, file);
  else if (ext == "igs" || ext == "iges") raw = read_iges(bytes, file);
  else throw InputError(file, "", "unknown point cloud format '." + ext + "' (expected xyz, ply, pcd, off, igs)");
  if (raw.positions.empty()) throw InputError(file, "", "no points in file");
  internal::check_coordinates(raw, file, "point");

  const double scale = metres_per(unit);
  PointCloud cloud;
  const auto n = static_cast<Eigen::Index>(raw.positions.size());
  cloud.P.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = raw.positions[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
      if (!std::isfinite(v)) throw InputError(file, "point " + std::to_string(i), "coordinate is not finite");
      cloud.P(i, k) = v * scale;
    }
  if (!raw.normals.empty()) {
    cloud.N.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Vector3d v(raw.normals[static_cast<std::size_t>(i)][0], raw.normals[static_cast<std::size_t>(i)][1],
                        raw.normals[static_cast<std::size_t>(i)][2]);
      const double len = v.norm();
      if (!std::isfinite(len) || len < 1e-12)
        throw InputError(file, "point " + std::to_string(i), "normal is zero or not finite");
      cloud.N.row(i) = v / len;
    }
  }
  warn_if_unit_looks_wrong(cloud.P, unit, file, progress);
  return cloud;
}

void write_point_cloud(const std::filesystem::path& path, const PointCloud& cloud, LengthUnit unit) {
  const std::string ext = lower_extension(path);
  const double inv = 1.0 / metres_per(unit);
  const bool normals = cloud.has_normals();
  if (ext == "xyz" || ext == "txt") {
    write_file_atomic(path, [&](std::ostream& out) {
      out << std::setprecision(9);
      for (Eigen::Index i = 0; i < cloud.size(); ++i) {
        out << cloud.P(i, 0) * inv << ' ' << cloud.P(i, 1) * inv << ' ' << cloud.P(i, 2) * inv;
        if (normals) out << ' ' << cloud.N(i, 0) << ' ' << cloud.N(i, 1) << ' ' << cloud.N(i, 2);
        out << '\n';
      }
    });
  } else if (ext == "ply") {
    write_file_atomic(path, [&](std::ostream& out) {
      out << "ply\nformat binary_little_endian 1.0\ncomment arthro point cloud, unit " << to_string(unit)
          << "\nelement vertex " << cloud.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
      if (normals) out << "property double nx\nproperty double ny\nproperty double nz\n";
      out << "end_header\n";
      for (Eigen::Index i = 0; i < cloud.size(); ++i) {
        double rec[6] = {cloud.P(i, 0) * inv, cloud.P(i, 1) * inv, cloud.P(i, 2) * inv, 0, 0, 0};
        if (normals) { rec[3] = cloud.N(i, 0); rec[4] = cloud.N(i, 1); rec[5] = cloud.N(i, 2); }
        out.write(reinterpret_cast<const char*>(rec), static_cast<std::streamsize>(sizeof(double) * (normals ? 6 : 3)));
      }
    });
  } else {
    throw InputError(path.string(), "", "cannot write point clouds as '." + ext + "' (use .xyz or .ply)");
  }
}

}  // namespace arthro::mesh
