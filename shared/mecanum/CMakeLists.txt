# Mecanum platform kinematics (mobile-robot paper, Table 1): pure math on Eigen, no I/O.
add_library(relay_mecanum
  src/mecanum_params.cpp
  src/mecanum_kinematics.cpp
  src/odometry.cpp
)
add_library(relay::mecanum ALIAS relay_mecanum)
target_include_directories(relay_mecanum PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_mecanum PUBLIC cxx_std_20)
target_link_libraries(relay_mecanum PUBLIC relay::shared Eigen3::Eigen)
