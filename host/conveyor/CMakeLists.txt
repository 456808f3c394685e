# The conveyor cell's perception on the host: parts found on the belt with the GMM motion
# detector of relay::perception (K = 3), measured by their image moments, and tracked with stable
# ids. Outputs are pixels and seconds; the cell's geometry (shared/cell) turns them into
# millimetres, a belt speed and a pick.
add_library(relay_conveyor
  src/assignment.cpp
  src/conveyor_perception.cpp
  src/input_error.cpp
  src/part.cpp
  src/part_detector.cpp
  src/part_tracker.cpp
  src/region_properties.cpp
  src/track.cpp
  src/track_event.cpp
)
add_library(relay::conveyor ALIAS relay_conveyor)
target_include_directories(relay_conveyor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_conveyor PUBLIC cxx_std_20)
target_link_libraries(relay_conveyor
  PUBLIC relay::perception relay::cell relay::shared
  PRIVATE spdlog::spdlog)
