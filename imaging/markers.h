#pragma once
// Automatic detection of circular skin markers (coloured or retro-reflective stickers) in a
// photograph: colour threshold, blob analysis, sub-pixel centroids.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace arthro::imaging {

enum class MarkerColour { green, red, blue, bright, custom };

struct MarkerConfig {
  MarkerColour colour = MarkerColour::green;
  /// custom colour: HSV box, OpenCV scale (H 0-180, S and V 0-255); red wraps around H = 0.
  Eigen::Vector3d hsv_lo{35, 80, 50}, hsv_hi{85, 255, 255};
  double min_diameter_px = 6.0;    ///< blobs smaller than this are noise
  double max_diameter_px = 600.0;  ///< and larger than this are not stickers
  double min_circularity = 0.7;    ///< 4 pi area / perimeter^2 (1 for a disc)
};

struct Blob {
  Eigen::Vector2d centre_px;  ///< intensity-weighted centroid
  double diameter_px = 0;     ///< of the disc of the same area
  double circularity = 0;
};

struct Detection {
  int width = 0, height = 0;
  std::vector<Blob> markers;   ///< accepted blobs, largest first
  std::vector<Blob> rejected;  ///< coloured blobs that failed size or shape (for the annotated image)
};

/// Finds the markers in an image file. InputError when the file cannot be read as an image.
Detection detect_markers(const std::string& image_path, const MarkerConfig& config);

/// The input image with accepted markers (green circles, numbered), rejected blobs (red) and,
/// when `triangle` holds three points, the triangle drawn; written as PNG/JPEG by extension.
void write_annotated(const std::string& image_path, const std::string& out_path, const Detection& detection,
                     const std::vector<Eigen::Vector2d>& triangle);

/// Width and height of an image file [px]; InputError when it cannot be read as an image.
Eigen::Vector2i image_size(const std::string& image_path);

/// Reads "green", "red", "blue", "bright"; InputError naming the value otherwise.
MarkerColour parse_marker_colour(const std::string& name);

}  // namespace arthro::imaging
