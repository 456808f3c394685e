# Obstacle-avoidance decisions from one laser scan: the paper's rule and a corridor variant.
# Pure computation: no I/O, no clock.
add_library(relay_decision
  src/decision.cpp
  src/avoidance_policy.cpp
  src/obstacle_avoidance.cpp
  src/corridor_policy.cpp
  src/turn_hysteresis.cpp
)
add_library(relay::decision ALIAS relay_decision)
target_include_directories(relay_decision PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_decision PUBLIC cxx_std_20)
target_link_libraries(relay_decision PUBLIC relay::shared)
