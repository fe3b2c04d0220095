cmake_minimum_required(VERSION 3.25)
project(ace VERSION 0.1.0 DESCRIPTION "Ace table tennis robot controller" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ACE_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(ACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(zstd REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core dnn calib3d imgproc)
find_package(Ceres 2.1 REQUIRED)
# Tests write small ONNX models with known weights through ONNX's own protobuf classes.
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
# sd_notify(3) for the systemd service (READY=1, WATCHDOG=1).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

include(tools/cmake/AceModule.cmake)

enable_testing()
add_subdirectory(src)
add_subdirectory(tools)
add_subdirectory(tests)
