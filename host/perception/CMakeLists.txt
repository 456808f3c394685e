# Host perception: frame sources, GMM motion detection, our SURF (cv::Feature2D), target
# recognition with RANSAC, window of attention, dynamic obstacles, grasp bins, per-frame pipeline,
# target bearing and range, and the runner thread. Knows nothing about the database: results
# leave through DetectionSink. Its benchmark is bench/perception.
add_library(relay_perception
  src/attention_tracker.cpp
  src/detection.cpp
  src/detection_sink.cpp
  src/dynamic_obstacle_detector.cpp
  src/fast_hessian.cpp
  src/feature_matching.cpp
  src/grasp_bin_selector.cpp
  src/hessian_filter.cpp
  src/motion_detector.cpp
  src/overlay.cpp
  src/perception_pipeline.cpp
  src/perception_runner.cpp
  src/scene_synthesizer.cpp
  src/surf.cpp
  src/surf_descriptor.cpp
  src/surf_simd.cpp
  src/target_geometry.cpp
  src/target_observation.cpp
  src/target_recognizer.cpp
  src/video_capture_source.cpp
)
add_library(relay::perception ALIAS relay_perception)
target_include_directories(relay_perception PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(relay_perception SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_features(relay_perception PUBLIC cxx_std_20)
target_link_libraries(relay_perception
  PUBLIC ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE spdlog::spdlog)

