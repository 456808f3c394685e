# PNG output, drawn with OpenCV's core/imgproc/imgcodecs: the benchmarks' charts (horizontal bars,
# grouped bars, latency histograms) for relay-db and relay-host bench perception, and the plot
# canvas (world-to-pixel axes, text, save) on which relay::sim_robot draws a run's path and a scan.
# One palette for all of them. The robot-side daemon never links it.
add_library(relay_report
  src/bar_chart.cpp
  src/grouped_bar_chart.cpp
  src/histogram.cpp
  src/palette.cpp
  src/plot_canvas.cpp
)
add_library(relay::report ALIAS relay_report)
target_include_directories(relay_report PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Public: palette.hpp and plot_canvas.hpp speak cv::Scalar and cv::Mat.
target_include_directories(relay_report SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(relay_report PUBLIC opencv_core PRIVATE relay::shared opencv_imgproc
  opencv_imgcodecs)
