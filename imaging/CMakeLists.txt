# OpenCV (core, imgproc, calib3d, aruco) stays in this folder's .cpp files. Images are read and
# written with libpng and libjpeg (internal/image_io.h says why not OpenCV's imgcodecs).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d aruco)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)

add_library(arthro_imaging
  camera.cpp
  goniometer.cpp
  internal/image_io.cpp
  markers.cpp
  triangle.cpp
)
target_link_libraries(arthro_imaging PUBLIC arthro_common PRIVATE ${OpenCV_LIBS} PNG::PNG JPEG::JPEG)
target_include_directories(arthro_imaging SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
