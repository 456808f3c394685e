# The simulated conveyor cell: a belt carrying parts (BeltWorld), the overhead web camera that
# renders it (OverheadCamera), the scenario they are built from and the ground-truth log. No
# clock, no network: a main or a test steps the world and asks for frames.
add_library(relay_sim_conveyor
  src/belt_speed.cpp
  src/belt_texture.cpp
  src/belt_world.cpp
  src/conveyor_scenario.cpp
  src/frame_truth.cpp
  src/ground_truth_log.cpp
  src/lighting.cpp
  src/overhead_camera.cpp
  src/surround.cpp
)
add_library(relay::sim_conveyor ALIAS relay_sim_conveyor)
target_include_directories(relay_sim_conveyor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(relay_sim_conveyor SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_features(relay_sim_conveyor PUBLIC cxx_std_20)
target_link_libraries(relay_sim_conveyor
  PUBLIC relay::shared relay::cell relay::cli opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc)
target_compile_definitions(relay_sim_conveyor PUBLIC
  RELAY_SIM_CONVEYOR_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/robot-relay/conveyor-scenarios
  FILES_MATCHING PATTERN "*.json")
