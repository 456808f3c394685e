# The simulated robot: world, laser and drives closed through forward Mecanum kinematics, plus the
# PNG plots of a run (path over the world, one scan with the paper's thresholds), drawn on
# relay::report's plot canvas and palette.
add_library(relay_sim_robot
  src/trajectory.cpp
  src/run_summary.cpp
  src/path_plot.cpp
  src/scan_plot.cpp
  src/robot_simulator.cpp
)
add_library(relay::sim_robot ALIAS relay_sim_robot)
target_include_directories(relay_sim_robot PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(relay_sim_robot PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_features(relay_sim_robot PUBLIC cxx_std_20)
target_link_libraries(relay_sim_robot
  PUBLIC relay::sim_world relay::sim_laser relay::sim_drive relay::mecanum relay::report
         Boost::headers nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs spdlog::spdlog)

add_executable(relay-sim-robot apps/relay_sim_robot_main.cpp)
target_link_libraries(relay-sim-robot PRIVATE relay::sim_robot relay::cli)
install(TARGETS relay-sim-robot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
