cmake_minimum_required(VERSION 3.25)
project(robot_relay VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 reports -Wrestrict inside libstdc++ for `"literal" + std::string&&` (GCC bug 105329), a
# false positive in code that is correct; newer GCC no longer does.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()

# Boost 1.74's Asio enables C++20 coroutines only for GCC; clang 14 (the sanitizer and fuzz builds)
# has them too. Its awaitable.hpp uses std::exchange without including <utility>, which GCC's
# headers happen to pull in and clang's view of them does not.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_compile_definitions(BOOST_ASIO_HAS_CO_AWAIT=1 BOOST_ASIO_HAS_STD_COROUTINE=1)
  add_compile_options(-include utility)
  # clang 14's -fsanitize=function emits relocations across sections in coroutine frames that
  # its own assembler then refuses ("Cannot represent a difference across sections"). The other
  # UBSan checks stay on.
  add_compile_options(-fno-sanitize=function)
endif()

# gold links the test executables three to five times faster than BFD ld (2.2 s against 0.7 s
# for the robot daemon's tests), which is a minute of every build in CI; it ships with binutils.
include(CheckLinkerFlag)
check_linker_flag(CXX "-fuse-ld=gold" RELAY_HAS_GOLD)
if(RELAY_HAS_GOLD)
  add_link_options(-fuse-ld=gold)
endif()

include(GNUInstallDirs)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog 1.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio video features2d calib3d bgsegm)

# Where the tools look for migrations and the embedded cluster when nothing else is configured:
# the installed share directory wins when present, the source tree serves builds run in place.
set(RELAY_SCHEMA_DIR_SOURCE "${PROJECT_SOURCE_DIR}/schema")
set(RELAY_SCHEMA_DIR_INSTALLED "${CMAKE_INSTALL_FULL_DATADIR}/robot-relay/schema")
set(RELAY_PG_LOCAL_DIR "${PROJECT_SOURCE_DIR}/.pg-local" CACHE PATH
    "Metadata directory of the embedded PostgreSQL cluster (written by deploy/pg-local)")

add_subdirectory(shared)
add_subdirectory(shared/mecanum)
add_subdirectory(shared/cli)
add_subdirectory(shared/signing)
add_subdirectory(shared/cell)
add_subdirectory(db)
add_subdirectory(report)
add_subdirectory(db/cli)
add_subdirectory(lower)
add_subdirectory(host)
add_subdirectory(bench)
add_subdirectory(sim)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)

install(DIRECTORY schema/ DESTINATION ${CMAKE_INSTALL_DATADIR}/robot-relay/schema FILES_MATCHING PATTERN "*.sql")
install(PROGRAMS deploy/pg-local deploy/install-deps DESTINATION ${CMAKE_INSTALL_DATADIR}/robot-relay/deploy)
