find_package(Python COMPONENTS Interpreter REQUIRED)
find_package(GTest REQUIRED)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.distribution('example-robot-data').locate_file('cmeel.prefix/share/example-robot-data/robots/b1_description/urdf/b1-z1.urdf'))"
  OUTPUT_VARIABLE LEGSTIFF_B1_Z1_URDF OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)

file(GLOB LEGSTIFF_CPP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/test_*.cpp)
list(FILTER LEGSTIFF_CPP_TESTS EXCLUDE REGEX "(test_support|test_controller_no_malloc)\\.cpp$")
add_executable(legstiff_tests ${LEGSTIFF_CPP_TESTS} cpp/test_support.cpp cpp/alloc_counter.cpp)
target_link_libraries(legstiff_tests PRIVATE legstiff_planning GTest::gtest_main)
# Built as a few unity files: the test files instantiate the same Eigen and GoogleTest templates, and compiling them
# once per batch rather than once per file is most of CI's test build (each file's helpers have names of their own).
set_target_properties(legstiff_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 10)
set_source_files_properties(cpp/test_support.cpp cpp/alloc_counter.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# The B1+Z1 tests are part of the suite: without example-robot-data the test build does not configure.
if(NOT EXISTS "${LEGSTIFF_B1_Z1_URDF}")
  message(FATAL_ERROR "example-robot-data not found in ${Python_EXECUTABLE}: pip install example-robot-data")
endif()
target_compile_definitions(legstiff_tests PRIVATE LEGSTIFF_B1_Z1_URDF="${LEGSTIFF_B1_Z1_URDF}")
include(GoogleTest)
gtest_discover_tests(legstiff_tests DISCOVERY_TIMEOUT 60)

# The Python tests run against the installed package, from outside the source tree, on every core (pytest-xdist;
# worksteal, because one closed-loop run can take a tenth of the whole).
add_test(NAME pytest COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider -n auto --dist worksteal
                             "${CMAKE_CURRENT_SOURCE_DIR}/python"
         WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")

# The C++ library installed and consumed on its own through find_package, as an embedding user would.
# Debian's own CMake too, where another one runs the build: its find_package picks among Debian's side-by-side
# configs differently (NLopt's C build over the C++ one, at 3.25).
find_program(LEGSTIFF_DEBIAN_CMAKE cmake PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME cpp_standalone_example
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/standalone
                 -DPIP_PYTHON=${Python_EXECUTABLE} -DGENERATOR=${CMAKE_GENERATOR} -DB1_Z1_URDF=${LEGSTIFF_B1_Z1_URDF}
                 -DDEBIAN_CMAKE=${LEGSTIFF_DEBIAN_CMAKE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/standalone_example.cmake)
set_tests_properties(cpp_standalone_example PROPERTIES TIMEOUT 900)

# The control sources again, with Eigen's run-time allocation check and assertions on (see the test's header).
get_target_property(LEGSTIFF_CONTROL_SRCS legstiff_control SOURCES)
add_executable(legstiff_no_malloc_tests cpp/test_controller_no_malloc.cpp cpp/test_support.cpp
               ${LEGSTIFF_CONTROL_SRCS} ${PROJECT_SOURCE_DIR}/cpp/src/urdf.cpp)
target_include_directories(legstiff_no_malloc_tests PRIVATE ${PROJECT_SOURCE_DIR}/cpp/include)
target_compile_definitions(legstiff_no_malloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC
                           LEGSTIFF_B1_Z1_URDF="${LEGSTIFF_B1_Z1_URDF}")
target_compile_options(legstiff_no_malloc_tests PRIVATE -UNDEBUG)
# The library's sources as unity files too (they share no file-local names; the test file stays on its own).
set_target_properties(legstiff_no_malloc_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 9)
set_source_files_properties(cpp/test_controller_no_malloc.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(legstiff_no_malloc_tests PRIVATE Eigen3::Eigen eiquadprog::eiquadprog tinyxml2::tinyxml2
                      Threads::Threads GTest::gtest_main)
gtest_discover_tests(legstiff_no_malloc_tests DISCOVERY_TIMEOUT 60)
