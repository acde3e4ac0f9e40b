# C++ programs that embed legstiff without Python, built against an installed prefix:
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH=<prefix>
# (<prefix> holds legstiff and eiquadprog: see the README's C++-only install.)
cmake_minimum_required(VERSION 3.18)
project(legstiff_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(legstiff REQUIRED COMPONENTS control)
add_executable(control_loop control_loop.cpp)
target_link_libraries(control_loop PRIVATE legstiff::control)
add_executable(realtime_loop realtime_loop.cpp)
target_link_libraries(realtime_loop PRIVATE legstiff::control)
if(TARGET legstiff::planning)
  # Loads a robot from URDF: the planning target is needed for the reader.
  add_executable(urdf_info urdf_info.cpp)
  target_link_libraries(urdf_info PRIVATE legstiff::planning)
endif()
