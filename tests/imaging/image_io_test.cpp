// The photos' reader and writer (imaging/internal/image_io.h) against OpenCV's imgcodecs, which
// the tests still link: the same pixels for every PNG kind and for JPEG in colour and grey, the
// EXIF orientation applied as cv::imread applies it, and clear errors for what it cannot read.
#include "imaging/internal/image_io.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "common/error.h"
#include "support/temp_dir.h"

namespace arthro::imaging {
namespace {

namespace fs = std::filesystem;
using internal::Pixels;
using test::TempDir;

// A photo-like test image: smooth gradients, a few edges, noise.
cv::Mat test_image(int width, int height) {
  cv::Mat img(height, width, CV_8UC3);
  cv::RNG rng(7);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int edge = (x / 17 + y / 13) % 2 == 0 ? 40 : 0;
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(x * 255 / width + edge + rng.uniform(-6, 6)),
                                          cv::saturate_cast<uchar>(y * 255 / height + rng.uniform(-6, 6)), cv::saturate_cast<uchar>((x + y) % 256));
    }
  return img;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string encoded(const cv::Mat& img, const std::string& ext, const std::vector<int>& params = {}) {
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, img, buf, params));
  return std::string(buf.begin(), buf.end());
}

void expect_same(const cv::Mat& a, const cv::Mat& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  ASSERT_EQ(a.type(), b.type()) << what;
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << what;
}

TEST(ImageIo, reads_every_png_kind_as_cv_imread_does) {
  TempDir dir;
  const cv::Mat bgr = test_image(97, 61);
  cv::Mat grey, bgra, grey16, bgr16, grey_alpha;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  for (int y = 0; y < bgra.rows; ++y)
    for (int x = 0; x < bgra.cols; ++x) bgra.at<cv::Vec4b>(y, x)[3] = static_cast<uchar>((x * 7 + y) % 256);
  bgr.convertTo(bgr16, CV_16UC3, 257.0);
  grey.convertTo(grey16, CV_16UC1, 257.0, 3);
  const std::vector<std::pair<std::string, cv::Mat>> kinds{
      {"rgb8", bgr}, {"grey8", grey}, {"rgba8", bgra}, {"rgb16", bgr16}, {"grey16", grey16}};
  for (const auto& [name, img] : kinds) {
    const fs::path file = dir / (name + ".png");
    write_bytes(file, encoded(img, ".png"));
    expect_same(internal::read_image(file.string(), Pixels::colour), cv::imread(file.string(), cv::IMREAD_COLOR), file.string() + " colour");
    expect_same(internal::read_image(file.string(), Pixels::grey), cv::imread(file.string(), cv::IMREAD_GRAYSCALE), file.string() + " grey");
  }
  // A 1-bit grey PNG (palette-free, expanded to 8 bits).
  cv::Mat bits = grey > 128;
  const fs::path file = dir / "bits.png";
  write_bytes(file, encoded(bits, ".png", {cv::IMWRITE_PNG_BILEVEL, 1}));
  expect_same(internal::read_image(file.string(), Pixels::grey), cv::imread(file.string(), cv::IMREAD_GRAYSCALE), "1-bit grey");
  expect_same(internal::read_image(file.string(), Pixels::colour), cv::imread(file.string(), cv::IMREAD_COLOR), "1-bit as colour");
}

TEST(ImageIo, reads_jpeg_in_colour_and_grey_as_cv_imread_does) {
  TempDir dir;
  const cv::Mat bgr = test_image(161, 103);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  for (const auto& [name, img, params] : std::vector<std::tuple<std::string, cv::Mat, std::vector<int>>>{
           {"baseline", bgr, {cv::IMWRITE_JPEG_QUALITY, 90}},
           {"progressive", bgr, {cv::IMWRITE_JPEG_QUALITY, 80, cv::IMWRITE_JPEG_PROGRESSIVE, 1}},
           {"grey", grey, {cv::IMWRITE_JPEG_QUALITY, 90}}}) {
    const fs::path file = dir / (name + ".jpg");
    write_bytes(file, encoded(img, ".jpg", params));
    expect_same(internal::read_image(file.string(), Pixels::colour), cv::imread(file.string(), cv::IMREAD_COLOR), name + " colour");
    expect_same(internal::read_image(file.string(), Pixels::grey), cv::imread(file.string(), cv::IMREAD_GRAYSCALE), name + " grey");
  }
}

// The JPEG with an EXIF APP1 segment inserted after its start-of-image marker: a TIFF header in
// either byte order and one IFD entry, Orientation (SHORT, count 1, the value left-justified in
// the entry's 4-byte field).
std::string with_orientation(const std::string& jpeg, int orientation, bool little_endian) {
  const auto bytes = [&](std::uint32_t v, int n) {
    std::string out;
    for (int i = 0; i < n; ++i) out += static_cast<char>(little_endian ? v >> (8 * i) : v >> (8 * (n - 1 - i)));
    return out;
  };
  const std::string tiff = (little_endian ? std::string("II") : std::string("MM")) + bytes(42, 2) + bytes(8, 4) + bytes(1, 2) + bytes(0x0112, 2) + bytes(3, 2) +
                           bytes(1, 4) + bytes(static_cast<std::uint32_t>(orientation), 2) + bytes(0, 2) + bytes(0, 4);
  const std::string app1 = std::string("Exif\0\0", 6) + tiff;
  const std::size_t length = app1.size() + 2;
  const std::string segment = std::string("\xFF\xE1", 2) + static_cast<char>(length >> 8) + static_cast<char>(length & 0xFF) + app1;
  return jpeg.substr(0, 2) + segment + jpeg.substr(2);
}

TEST(ImageIo, turns_a_jpeg_upright_by_its_exif_orientation_as_cv_imread_does) {
  TempDir dir;
  const cv::Mat bgr = test_image(64, 40);
  const std::string jpeg = encoded(bgr, ".jpg", {cv::IMWRITE_JPEG_QUALITY, 95});
  for (int orientation = 1; orientation <= 8; ++orientation)
    for (const bool little : {true, false}) {
      std::string name = "o";
      name += std::to_string(orientation);
      name += little ? "_ii.jpg" : "_mm.jpg";
      const fs::path file = dir / name;
      write_bytes(file, with_orientation(jpeg, orientation, little));
      const cv::Mat ours = internal::read_image(file.string(), Pixels::colour);
      expect_same(ours, cv::imread(file.string(), cv::IMREAD_COLOR), file.string());
      EXPECT_EQ(ours.cols, orientation >= 5 ? 40 : 64) << orientation;
    }
}

TEST(ImageIo, writes_png_losslessly_and_jpeg_at_quality_95) {
  TempDir dir;
  const cv::Mat bgr = test_image(80, 50);
  const fs::path png = dir / "a.png", jpg = dir / "a.JPG";
  write_bytes(png, internal::encode_image(bgr, png.string()));
  expect_same(cv::imread(png.string(), cv::IMREAD_COLOR), bgr, "png round trip");
  write_bytes(jpg, internal::encode_image(bgr, jpg.string()));
  const cv::Mat back = cv::imread(jpg.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), bgr.size());
  EXPECT_GT(cv::PSNR(back, bgr), 30.0);
  // The same bytes as OpenCV's encoder at its default quality.
  EXPECT_EQ(internal::encode_image(bgr, jpg.string()), encoded(bgr, ".jpg"));
  EXPECT_THROW(internal::encode_image(bgr, (dir / "a.tif").string()), InputError);
}

TEST(ImageIo, refuses_what_it_cannot_read_naming_the_file) {
  TempDir dir;
  const cv::Mat bgr = test_image(60, 40);
  const std::string png = encoded(bgr, ".png"), jpg = encoded(bgr, ".jpg");
  const std::vector<std::pair<std::string, std::string>> bad{
      {"empty.png", ""},
      {"truncated.png", png.substr(0, png.size() / 2)},
      {"header_only.png", png.substr(0, 40)},
      {"truncated.jpg", jpg.substr(0, 300)},
      {"cut_in_the_scan.jpg", jpg.substr(0, jpg.size() * 7 / 10)},
      {"a.bmp", encoded(bgr, ".bmp")},
      {"text.jpg", "not an image at all"}};
  for (const auto& [name, bytes] : bad) {
    const fs::path file = dir / name;
    write_bytes(file, bytes);
    try {
      internal::read_image(file.string(), Pixels::colour);
      ADD_FAILURE() << name << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(internal::read_image((dir / "missing.png").string(), Pixels::colour), InputError);
}

}  // namespace
}  // namespace arthro::imaging
