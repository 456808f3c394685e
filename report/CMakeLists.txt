# Charts written as PNG (benchmark bars, latency histograms, paths). Links only OpenCV's
# core/imgproc/imgcodecs; the robot-side daemon never links it.
add_library(relay_report
  src/bar_chart.cpp
  src/histogram.cpp
  src/canvas.cpp
)
add_library(relay::report ALIAS relay_report)
target_include_directories(relay_report PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(relay_report PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(relay_report PRIVATE relay::shared opencv_core opencv_imgproc opencv_imgcodecs)
