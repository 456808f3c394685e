# The simulated robot closed through the world: the avoidance loop end to end (faster than real
# time), the drives-to-world coupling under a CANopen master, the plots and the executable.
add_executable(sim_robot_closed_loop_test sim_robot_closed_loop_test.cpp)
target_include_directories(sim_robot_closed_loop_test PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sim_robot_closed_loop_test PRIVATE relay::sim_robot relay::laser
  relay::decision relay::mecanum opencv_core opencv_imgproc opencv_imgcodecs spdlog::spdlog
  GTest::gtest_main)
gtest_discover_tests(sim_robot_closed_loop_test TEST_PREFIX "sim_robot_closed_loop."
  DISCOVERY_TIMEOUT 30)

add_executable(sim_robot_simulator_test sim_robot_simulator_test.cpp)
target_include_directories(sim_robot_simulator_test PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sim_robot_simulator_test PRIVATE relay::sim_robot relay::canopen relay_test_loopback
  opencv_core opencv_imgproc opencv_imgcodecs spdlog::spdlog nlohmann_json::nlohmann_json
  GTest::gtest_main)
target_compile_definitions(sim_robot_simulator_test PRIVATE
  RELAY_SIM_ROBOT_EXE="$<TARGET_FILE:relay-sim-robot>")
add_dependencies(sim_robot_simulator_test relay-sim-robot)
gtest_discover_tests(sim_robot_simulator_test TEST_PREFIX "sim_robot_simulator."
  DISCOVERY_TIMEOUT 30)
