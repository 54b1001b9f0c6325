#pragma once
// The photos' files: PNG and JPEG, read and written with libpng and libjpeg directly. OpenCV's
// imgcodecs would do it too, but it links about 120 more shared libraries (GDAL, GDCM, HEIF,
// Poppler, ...) that cost every arthro process, whatever its command, about 0.1 s and 44 MB to
// load (docs/benchmarks.md, "Start-up"). Private to imaging/ (OpenCV stays out of public headers).
#include <opencv2/core.hpp>
#include <string>

namespace arthro::imaging::internal {

enum class Pixels { colour, grey };

/// The image in `path` as 8-bit BGR or grey, the pixels cv::imread gives with IMREAD_COLOR or
/// IMREAD_GRAYSCALE: PNG of any bit depth and colour type (16-bit samples cut to 8 bits,
/// palettes expanded, alpha dropped, colour to grey by 0.299 R + 0.587 G + 0.114 B) or JPEG
/// (baseline or progressive; grey is the decoder's luma; the EXIF orientation applied).
/// InputError naming the file for a missing file, another format or a damaged image.
cv::Mat read_image(const std::string& path, Pixels pixels);

/// `bgr` (8-bit, 3 channels) encoded by the extension of `path`: .png, or .jpg/.jpeg at quality
/// 95 (OpenCV's default). InputError for another extension.
std::string encode_image(const cv::Mat& bgr, const std::string& path);

}  // namespace arthro::imaging::internal
