# Domain types shared by host and robot: no I/O, no database, no OpenCV.
add_library(relay_shared
  src/movement_mode.cpp
  src/command.cpp
  src/summary_stats.cpp
  src/time_text.cpp
)
add_library(relay::shared ALIAS relay_shared)
target_include_directories(relay_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_shared PUBLIC cxx_std_20)
