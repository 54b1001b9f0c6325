#include "imaging/internal/image_io.h"

#include <png.h>
// jpeglib.h needs size_t and FILE declared before it.
#include <cstddef>
#include <cstdio>
#include <jpeglib.h>
#include <jerror.h>

#include <csetjmp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <vector>

#include "common/error.h"
#include "common/file_name.h"
#include "common/read_file.h"

namespace arthro::imaging::internal {

namespace {

// Both libraries report errors by longjmp. The functions that call them keep only trivially
// destructible state across their setjmp (what is allocated is allocated before it, and the
// jump lands where everything still lives); the message is copied out and thrown from outside.
constexpr std::size_t kMessage = 200;

void check_size(const std::string& file, std::uint64_t width, std::uint64_t height, int channels) {
  if (width == 0 || height == 0) throw InputError(file, "", "the image has no pixels (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  check_input_bytes(width * height * static_cast<std::uint64_t>(channels), file, "the decoded image");
  if (width > 1u << 20 || height > 1u << 20)
    throw InputError(file, "", "the image is " + std::to_string(width) + "x" + std::to_string(height) + " pixels, over 1048576 on a side");
}

// ---------------------------------------------------------------------------------------------
// PNG

struct PngSource {
  const std::string& bytes;
  std::size_t at;
  char message[kMessage];
};

void png_read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (src->bytes.size() - src->at < n) png_error(png, "the file ends inside the image (truncated?)");
  std::memcpy(out, src->bytes.data() + src->at, n);
  src->at += n;
}

void png_fail(png_structp png, png_const_charp what) {
  auto* src = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(src->message, kMessage, "%s", what);
  png_longjmp(png, 1);
}

void png_ignore_warning(png_structp, png_const_charp) {}

struct PngHandles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngHandles() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

cv::Mat decode_png(const std::string& bytes, const std::string& file, Pixels pixels) {
  PngSource src{bytes, 0, {}};
  PngHandles h;
  h.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, png_fail, png_ignore_warning);
  if (h.png) h.info = png_create_info_struct(h.png);
  if (!h.png || !h.info) throw ProcessError(file + ": libpng could not start");
  png_set_read_fn(h.png, &src, png_read_bytes);
  png_uint_32 width = 0, height = 0;
  int depth = 0, type = 0;
  if (setjmp(png_jmpbuf(h.png))) throw InputError(file, "", std::string("not a readable PNG image: ") + src.message);
  png_read_info(h.png, h.info);
  png_get_IHDR(h.png, h.info, &width, &height, &depth, &type, nullptr, nullptr, nullptr);
  const bool colour = pixels == Pixels::colour;
  // The transformations cv::imread asks of libpng for 8-bit BGR or grey.
  if (depth == 16) png_set_strip_16(h.png);
  png_set_strip_alpha(h.png);
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(h.png);
  if ((type & PNG_COLOR_MASK_COLOR) == 0 && depth < 8) png_set_expand_gray_1_2_4_to_8(h.png);
  if ((type & PNG_COLOR_MASK_COLOR) != 0 && colour) png_set_bgr(h.png);
  else if (colour) png_set_gray_to_rgb(h.png);
  else if ((type & PNG_COLOR_MASK_COLOR) != 0) png_set_rgb_to_gray(h.png, PNG_ERROR_ACTION_NONE, 0.299, 0.587);
  png_set_interlace_handling(h.png);
  png_read_update_info(h.png, h.info);
  const int channels = colour ? 3 : 1;
  if (png_get_rowbytes(h.png, h.info) != static_cast<png_size_t>(width) * static_cast<png_size_t>(channels))
    throw InputError(file, "", "not a readable PNG image: unexpected row layout");
  check_size(file, width, height, channels);
  cv::Mat img(static_cast<int>(height), static_cast<int>(width), colour ? CV_8UC3 : CV_8UC1);
  std::vector<png_bytep> rows(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = img.ptr<png_byte>(static_cast<int>(y));
  if (setjmp(png_jmpbuf(h.png))) throw InputError(file, "", std::string("not a readable PNG image: ") + src.message);
  png_read_image(h.png, rows.data());
  png_read_end(h.png, nullptr);
  return img;
}

struct PngSink {
  std::string bytes;
  char message[kMessage];
};

void png_write_bytes(png_structp png, png_bytep data, png_size_t n) {
  static_cast<PngSink*>(png_get_io_ptr(png))->bytes.append(reinterpret_cast<const char*>(data), n);
}

void png_flush_nothing(png_structp) {}

void png_write_fail(png_structp png, png_const_charp what) {
  auto* sink = static_cast<PngSink*>(png_get_error_ptr(png));
  std::snprintf(sink->message, kMessage, "%s", what);
  png_longjmp(png, 1);
}

std::string encode_png(const cv::Mat& bgr, const std::string& file) {
  PngSink sink{{}, {}};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, png_write_fail, png_ignore_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, nullptr);
    throw ProcessError(file + ": libpng could not start");
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(bgr.rows));
  for (int y = 0; y < bgr.rows; ++y) rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(bgr.ptr<png_byte>(y));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw ProcessError(file + ": PNG encoding failed: " + sink.message);
  }
  png_set_write_fn(png, &sink, png_write_bytes, png_flush_nothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(bgr.cols), static_cast<png_uint_32>(bgr.rows), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_bgr(png);
  png_write_image(png, rows.data());
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return std::move(sink.bytes);
}

// ---------------------------------------------------------------------------------------------
// JPEG

struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[kMessage];
};

void jpeg_fail(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

// Warnings are ignored as cv::imread ignores them, but for one: data that ends before the image
// does (libjpeg would fill the rest grey). A truncated photo is an error.
void jpeg_warning(j_common_ptr cinfo, int level) {
  if (level < 0 && cinfo->err->msg_code == JWRN_JPEG_EOF) jpeg_fail(cinfo);
}

// The EXIF orientation tag (1-8) from the APP1 markers saved while reading the header; 1 (as
// stored) when there is none or it cannot be read.
int exif_orientation(const jpeg_decompress_struct& cinfo) {
  for (jpeg_saved_marker_ptr m = cinfo.marker_list; m != nullptr; m = m->next) {
    if (m->marker != JPEG_APP0 + 1 || m->data_length < 14 || std::memcmp(m->data, "Exif\0\0", 6) != 0) continue;
    const unsigned char* tiff = m->data + 6;
    const std::size_t n = m->data_length - 6;
    const bool little = tiff[0] == 'I' && tiff[1] == 'I';
    if (!little && !(tiff[0] == 'M' && tiff[1] == 'M')) return 1;
    const auto u16 = [&](std::size_t at) -> unsigned {
      return little ? tiff[at] | tiff[at + 1] << 8 : tiff[at] << 8 | tiff[at + 1];
    };
    const auto u32 = [&](std::size_t at) -> std::uint32_t {
      return little ? std::uint32_t{u16(at)} | std::uint32_t{u16(at + 2)} << 16 : std::uint32_t{u16(at)} << 16 | std::uint32_t{u16(at + 2)};
    };
    const std::uint32_t ifd = u32(4);
    if (ifd > n || n - ifd < 2) return 1;
    const unsigned entries = u16(ifd);
    for (unsigned e = 0; e < entries; ++e) {
      const std::size_t at = ifd + 2 + 12 * std::size_t{e};
      if (at + 12 > n) return 1;
      if (u16(at) == 0x0112) {  // Orientation, SHORT
        const unsigned value = u16(at + 8);
        return value >= 1 && value <= 8 ? static_cast<int>(value) : 1;
      }
    }
    return 1;
  }
  return 1;
}

// The image turned upright as its EXIF orientation says (the transforms cv::imread applies).
cv::Mat upright(cv::Mat img, int orientation) {
  cv::Mat out;
  switch (orientation) {
    case 2: cv::flip(img, out, 1); return out;
    case 3: cv::flip(img, out, -1); return out;
    case 4: cv::flip(img, out, 0); return out;
    case 5: cv::transpose(img, out); return out;
    case 6: cv::transpose(img, out); cv::flip(out, out, 1); return out;
    case 7: cv::transpose(img, out); cv::flip(out, out, -1); return out;
    case 8: cv::transpose(img, out); cv::flip(out, out, 0); return out;
    default: return img;
  }
}

struct JpegDecoder {
  jpeg_decompress_struct cinfo{};
  JpegError err{};
  bool created = false;
  ~JpegDecoder() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

cv::Mat decode_jpeg(const std::string& bytes, const std::string& file, Pixels pixels) {
  JpegDecoder d;
  d.cinfo.err = jpeg_std_error(&d.err.manager);
  d.err.manager.error_exit = jpeg_fail;
  d.err.manager.emit_message = jpeg_warning;
  if (setjmp(d.err.jump)) throw InputError(file, "", std::string("not a readable JPEG image: ") + d.err.message);
  jpeg_create_decompress(&d.cinfo);
  d.created = true;
  jpeg_mem_src(&d.cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<unsigned long>(bytes.size()));
  jpeg_save_markers(&d.cinfo, JPEG_APP0 + 1, 0xFFFF);
  jpeg_read_header(&d.cinfo, TRUE);
  if (d.cinfo.jpeg_color_space == JCS_CMYK || d.cinfo.jpeg_color_space == JCS_YCCK)
    throw InputError(file, "", "a CMYK JPEG (print colours); save the photo as an RGB JPEG or PNG");
  const bool colour = pixels == Pixels::colour;
  d.cinfo.out_color_space = colour ? JCS_EXT_BGR : JCS_GRAYSCALE;
  jpeg_calc_output_dimensions(&d.cinfo);
  check_size(file, d.cinfo.output_width, d.cinfo.output_height, colour ? 3 : 1);
  cv::Mat img(static_cast<int>(d.cinfo.output_height), static_cast<int>(d.cinfo.output_width), colour ? CV_8UC3 : CV_8UC1);
  if (setjmp(d.err.jump)) throw InputError(file, "", std::string("not a readable JPEG image: ") + d.err.message);
  jpeg_start_decompress(&d.cinfo);
  while (d.cinfo.output_scanline < d.cinfo.output_height) {
    JSAMPROW row = img.ptr<JSAMPLE>(static_cast<int>(d.cinfo.output_scanline));
    jpeg_read_scanlines(&d.cinfo, &row, 1);
  }
  const int orientation = exif_orientation(d.cinfo);
  jpeg_finish_decompress(&d.cinfo);
  return upright(img, orientation);
}

struct JpegEncoder {
  jpeg_compress_struct cinfo{};
  JpegError err{};
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  bool created = false;
  ~JpegEncoder() {
    if (created) jpeg_destroy_compress(&cinfo);
    std::free(buffer);
  }
};

std::string encode_jpeg(const cv::Mat& bgr, const std::string& file) {
  JpegEncoder e;
  e.cinfo.err = jpeg_std_error(&e.err.manager);
  e.err.manager.error_exit = jpeg_fail;
  e.err.manager.emit_message = jpeg_warning;
  if (setjmp(e.err.jump)) throw ProcessError(file + ": JPEG encoding failed: " + e.err.message);
  jpeg_create_compress(&e.cinfo);
  e.created = true;
  jpeg_mem_dest(&e.cinfo, &e.buffer, &e.size);
  e.cinfo.image_width = static_cast<JDIMENSION>(bgr.cols);
  e.cinfo.image_height = static_cast<JDIMENSION>(bgr.rows);
  e.cinfo.input_components = 3;
  e.cinfo.in_color_space = JCS_EXT_BGR;
  jpeg_set_defaults(&e.cinfo);
  jpeg_set_quality(&e.cinfo, 95, TRUE);
  jpeg_start_compress(&e.cinfo, TRUE);
  while (e.cinfo.next_scanline < e.cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(bgr.ptr<JSAMPLE>(static_cast<int>(e.cinfo.next_scanline)));
    jpeg_write_scanlines(&e.cinfo, &row, 1);
  }
  jpeg_finish_compress(&e.cinfo);
  return std::string(reinterpret_cast<const char*>(e.buffer), e.size);
}

}  // namespace

cv::Mat read_image(const std::string& path, Pixels pixels) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "no such image file");
  const std::string bytes = read_file(path, "image file");
  static const unsigned char png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), png_signature, 8) == 0) return decode_png(bytes, path, pixels);
  if (bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xFF && static_cast<unsigned char>(bytes[1]) == 0xD8 && static_cast<unsigned char>(bytes[2]) == 0xFF)
    return decode_jpeg(bytes, path, pixels);
  throw InputError(path, "", bytes.empty() ? "the image file is empty" : "not a PNG or JPEG image (arthro reads photos as PNG or JPEG)");
}

std::string encode_image(const cv::Mat& bgr, const std::string& path) {
  if (bgr.type() != CV_8UC3) throw ProcessError(path + ": only 8-bit BGR images are written");
  const std::string ext = lower_extension(path);
  if (ext == "png" || ext.empty()) return encode_png(bgr, path);
  if (ext == "jpg" || ext == "jpeg") return encode_jpeg(bgr, path);
  throw InputError(path, "", "cannot write an image as '." + ext + "' (use .png or .jpg)");
}

}  // namespace arthro::imaging::internal
