# OpenCV (core, imgproc, imgcodecs, calib3d, aruco) stays in this folder's .cpp files.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)

add_library(arthro_imaging
  camera.cpp
  goniometer.cpp
  markers.cpp
  triangle.cpp
)
target_link_libraries(arthro_imaging PUBLIC arthro_common PRIVATE ${OpenCV_LIBS})
target_include_directories(arthro_imaging SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
