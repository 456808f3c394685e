# Fuzz targets: one LLVMFuzzerTestOneInput per parser fed from outside the product.
#
# With RELAY_FUZZ=ON (clang, deploy/fuzz) each target links libFuzzer and explores new inputs.
# Otherwise each target links replay_main.cpp instead and becomes a CTest that runs it once on
# every file of its committed seed corpus and regression inputs, so that every build, sanitized
# or not, keeps the inputs fuzzing found answered the way the target asserts.
#
#   relay_fuzz_target(NAME SOURCES file.cpp... LIBS target...)
#
# reads its seeds from corpus/NAME and its kept crash inputs from regressions/NAME beside the
# CMakeLists.txt that calls it.
option(RELAY_FUZZ "Build the fuzz targets with libFuzzer (clang only)" OFF)

add_library(relay_fuzz_support INTERFACE)
target_include_directories(relay_fuzz_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

if(NOT RELAY_FUZZ)
  add_library(relay_fuzz_replay STATIC src/replay_main.cpp)
endif()

set(RELAY_FUZZ_TARGETS_FILE "${CMAKE_BINARY_DIR}/fuzz-targets.txt")
file(WRITE "${RELAY_FUZZ_TARGETS_FILE}" "")

function(relay_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  set(exe fuzz_${name})
  add_executable(${exe} ${F_SOURCES})
  target_link_libraries(${exe} PRIVATE relay_fuzz_support ${F_LIBS})
  set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
  set(regressions "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}")
  if(RELAY_FUZZ)
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    target_link_libraries(${exe} PRIVATE relay_fuzz_replay)
    if(BUILD_TESTING)
      add_test(NAME fuzz_replay.${name} COMMAND ${exe} ${corpus} ${regressions})
    endif()
  endif()
  # deploy/fuzz reads this: target name, executable, seed corpus, regression inputs.
  file(APPEND "${RELAY_FUZZ_TARGETS_FILE}"
       "${name}\t${CMAKE_CURRENT_BINARY_DIR}/${exe}\t${corpus}\t${regressions}\n")
endfunction()

add_subdirectory(laser)
add_subdirectory(can)
add_subdirectory(config)
add_subdirectory(firmata)
