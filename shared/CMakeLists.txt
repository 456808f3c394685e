# Domain types shared by host and robot: no I/O, no database, no OpenCV.
add_library(relay_shared
  src/movement_mode.cpp
  src/command.cpp
  src/summary_stats.cpp
  src/time_text.cpp
  src/scan_packing.cpp
  src/scan_summary.cpp
)
add_library(relay::shared ALIAS relay_shared)
target_include_directories(relay_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_shared PUBLIC cxx_std_20)
# The scan summary's angle must be PostgreSQL's float8 result bit for bit (multiply, round, add,
# round); GCC contracts across statements by default and Clang within expressions, either of
# which would emit a fused multiply-add on a target that has one.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/scan_summary.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
endif()
