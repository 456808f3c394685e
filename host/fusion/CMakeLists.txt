# Target approach: the latest target observation from perception steers the motions the
# obstacle-avoidance decision allows. Pure computation: no I/O, no clock (the caller passes now).
add_library(relay_fusion
  src/target_approach_policy.cpp
)
add_library(relay::fusion ALIAS relay_fusion)
target_include_directories(relay_fusion PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_fusion PUBLIC cxx_std_20)
target_link_libraries(relay_fusion PUBLIC relay::decision relay::perception relay::shared)
