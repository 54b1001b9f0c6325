#include "export/write_part.h"

#include <zlib.h>

#include <cstdint>
#include <cstring>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/file_name.h"
#include "common/number_text.h"
#include "common/version.h"
#include "mesh/mesh_io.h"

namespace arthro::exporter {

namespace {

std::string xml_escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

const char* three_mf_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::mm: return "millimeter";
    case LengthUnit::m: return "meter";
    case LengthUnit::in: return "inch";
  }
  return "millimeter";
}

// A minimal deterministic zip writer: deflated entries, DOS time 1980-01-01 00:00.
class ZipWriter {
 public:
  void add(const std::string& name, const std::string& data) {
    std::string compressed = deflate_raw(data);
    const auto crc = static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size())));
    if (data.size() > 0xFFFFFFFFu || compressed.size() > 0xFFFFFFFFu || out_.size() > 0xFFFFFFFFu)
      throw ProcessError("3MF entry " + name + " is larger than 4 GiB: the writer does not do zip64; write STL instead");
    Entry e{name, crc, static_cast<std::uint32_t>(compressed.size()), static_cast<std::uint32_t>(data.size()), static_cast<std::uint32_t>(out_.size())};
    u32(out_, 0x04034b50); u16(out_, 20); u16(out_, 0); u16(out_, 8); u16(out_, 0); u16(out_, kDosDate);
    u32(out_, e.crc); u32(out_, e.compressed); u32(out_, e.size);
    u16(out_, static_cast<std::uint16_t>(name.size())); u16(out_, 0);
    out_ += name;
    out_ += compressed;
    entries_.push_back(e);
  }

  std::string finish() {
    const auto directory_at = static_cast<std::uint32_t>(out_.size());
    for (const Entry& e : entries_) {
      u32(out_, 0x02014b50); u16(out_, 20); u16(out_, 20); u16(out_, 0); u16(out_, 8); u16(out_, 0); u16(out_, kDosDate);
      u32(out_, e.crc); u32(out_, e.compressed); u32(out_, e.size);
      u16(out_, static_cast<std::uint16_t>(e.name.size())); u16(out_, 0); u16(out_, 0); u16(out_, 0); u16(out_, 0);
      u32(out_, 0); u32(out_, e.offset);
      out_ += e.name;
    }
    const auto directory_size = static_cast<std::uint32_t>(out_.size() - directory_at);
    u32(out_, 0x06054b50); u16(out_, 0); u16(out_, 0);
    u16(out_, static_cast<std::uint16_t>(entries_.size())); u16(out_, static_cast<std::uint16_t>(entries_.size()));
    u32(out_, directory_size); u32(out_, directory_at); u16(out_, 0);
    return std::move(out_);
  }

 private:
  static constexpr std::uint16_t kDosDate = (0 << 9) | (1 << 5) | 1;  // 1980-01-01
  struct Entry {
    std::string name;
    std::uint32_t crc, compressed, size, offset;
  };
  static void u16(std::string& s, std::uint16_t v) { s += static_cast<char>(v & 0xFF); s += static_cast<char>(v >> 8); }
  static void u32(std::string& s, std::uint32_t v) { for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xFF); }

  static std::string deflate_raw(const std::string& data) {
    z_stream zs{};
    if (deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw ProcessError("zlib deflateInit2 failed");
    std::string out(deflateBound(&zs, static_cast<uLong>(data.size())), '\0');
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    zs.avail_in = static_cast<uInt>(data.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = static_cast<uInt>(out.size());
    const int rc = deflate(&zs, Z_FINISH);
    out.resize(zs.total_out);
    deflateEnd(&zs);
    if (rc != Z_STREAM_END) throw ProcessError("zlib deflate failed");
    return out;
  }

  std::string out_;
  std::vector<Entry> entries_;
};

}  // namespace

PartFormat part_format(const std::filesystem::path& path, bool ascii_stl) {
  const std::string ext = lower_extension(path);
  if (ext == "stl") return ascii_stl ? PartFormat::stl_ascii : PartFormat::stl;
  if (ext == "3mf") return PartFormat::three_mf;
  if (ext == "obj") return PartFormat::obj;
  if (ext == "ply") return PartFormat::ply;
  throw InputError(path.string(), "", "cannot write a part as '." + ext + "' (use .stl, .3mf, .obj or .ply)");
}

std::string part_header(const PartWriteOptions& options) {
  std::string header = std::string("arthro ") + kVersion;
  if (!options.parameter_hash.empty()) header += " params " + options.parameter_hash.substr(0, 16);
  return header;
}

std::string three_mf_bytes(const TriMesh& mesh, const PartWriteOptions& options) {
  const double inv = 1.0 / metres_per(options.unit);
  std::string model;
  model.reserve(static_cast<std::size_t>(mesh.num_vertices()) * 60 + static_cast<std::size_t>(mesh.num_faces()) * 50 + 1024);
  model += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"";
  model += three_mf_unit(options.unit);
  model += "\" xml:lang=\"en-US\" xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\">\n";
  model += " <metadata name=\"Application\">" + xml_escape(std::string("arthro ") + kVersion) + "</metadata>\n";
  if (!options.parameter_hash.empty())
    model += " <metadata name=\"Description\">parameter hash " + xml_escape(options.parameter_hash) + "</metadata>\n";
  model += " <resources>\n  <object id=\"1\" type=\"model\" name=\"" + xml_escape(options.name) + "\">\n   <mesh>\n    <vertices>\n";
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    model += "     <vertex x=\"";
    append_number(model, mesh.V(v, 0) * inv);
    model += "\" y=\"";
    append_number(model, mesh.V(v, 1) * inv);
    model += "\" z=\"";
    append_number(model, mesh.V(v, 2) * inv);
    model += "\"/>\n";
  }
  model += "    </vertices>\n    <triangles>\n";
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    model += "     <triangle v1=\"" + std::to_string(mesh.F(f, 0)) + "\" v2=\"" + std::to_string(mesh.F(f, 1)) + "\" v3=\"" +
             std::to_string(mesh.F(f, 2)) + "\"/>\n";
  }
  model += "    </triangles>\n   </mesh>\n  </object>\n </resources>\n <build>\n  <item objectid=\"1\"/>\n </build>\n</model>\n";

  ZipWriter zip;
  zip.add("[Content_Types].xml",
          "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
          "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n"
          " <Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n"
          " <Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n"
          "</Types>\n");
  zip.add("_rels/.rels",
          "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
          "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n"
          " <Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n"
          "</Relationships>\n");
  zip.add("3D/3dmodel.model", model);
  return zip.finish();
}

void write_part(const std::filesystem::path& path, const TriMesh& mesh, const PartWriteOptions& options) {
  const PartFormat format = part_format(path, options.ascii_stl);
  if (format == PartFormat::three_mf) {
    write_file_atomic(path, three_mf_bytes(mesh, options));
    return;
  }
  mesh::MeshWriteOptions m;
  m.unit = options.unit;
  m.ascii_stl = format == PartFormat::stl_ascii;
  m.header = part_header(options);
  mesh::write_mesh(path, mesh, m);
}

}  // namespace arthro::exporter
