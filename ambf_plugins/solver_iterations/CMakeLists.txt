# Builds the solver-iterations plugin against an AMBF 2.0 build:
#   cmake -S . -B build -DAMBF_DIR=/path/to/ambf/build && cmake --build build
cmake_minimum_required(VERSION 3.10)
project(ambf_force_solver_iterations CXX)
set(CMAKE_CXX_STANDARD 11)
find_package(AMBF REQUIRED)
add_definitions(${AMBF_DEFINITIONS})
include_directories(${AMBF_INCLUDE_DIRS})
# The simulator already holds AMBF's framework: the plugin uses its headers only.
add_library(ambf_force_solver_iterations MODULE solver_iterations.cpp)
set_target_properties(ambf_force_solver_iterations PROPERTIES PREFIX "lib")
