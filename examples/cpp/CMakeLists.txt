# A C++ control loop that embeds legstiff without Python:
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH="<legstiff prefix>;<site-packages>/cmeel.prefix"
cmake_minimum_required(VERSION 3.18)
project(legstiff_loop LANGUAGES CXX)
find_package(legstiff REQUIRED)
add_executable(control_loop control_loop.cpp)
target_link_libraries(control_loop PRIVATE legstiff::legstiff)
