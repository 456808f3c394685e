# The conveyor pick cell's geometry and the arm's kinematics (conveyor-cell paper): image scale,
# work volume, base angle, belt velocity, planar 2R IK and interception. Pure math, no I/O.
add_library(relay_cell
  src/cell_error.cpp
  src/cell_points.cpp
  src/pixel_scale.cpp
  src/work_volume.cpp
  src/base_angle.cpp
  src/belt_velocity.cpp
  src/planar_arm.cpp
  src/cell_layout.cpp
  src/pick_target.cpp
  src/interception.cpp
)
add_library(relay::cell ALIAS relay_cell)
target_include_directories(relay_cell PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_cell PUBLIC cxx_std_20)
target_link_libraries(relay_cell PUBLIC relay::shared)
