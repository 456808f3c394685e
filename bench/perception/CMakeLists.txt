# The perception benchmark behind `relay-host bench perception`: detect+describe times of the
# grasping paper's Table 1 cases, matching quality against ground truth, per-frame pipeline fps,
# the issue's targets; CSV and PNG (relay::report) under --out. Measures relay::perception from
# outside; sets nothing process-wide (the allocator setting is the executable's).
add_library(relay_bench_perception
  src/bench_common.cpp
  src/bench_scenes.cpp
  src/detector_timing.cpp
  src/matching_quality.cpp
  src/pipeline_rate.cpp
  src/bench_output.cpp
  src/perception_bench.cpp
  src/perception_bench_options.cpp
)
add_library(relay::bench_perception ALIAS relay_bench_perception)
target_include_directories(relay_bench_perception PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_bench_perception PUBLIC cxx_std_20)
target_link_libraries(relay_bench_perception
  PUBLIC relay::cli
  PRIVATE relay::perception relay::report relay::shared spdlog::spdlog)
