cmake_minimum_required(VERSION 3.18)
project(legstiff VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(LEGSTIFF_BUILD_PLANNING "Build legstiff::planning (planner, URDF reader; needs tinyxml2, Ipopt, NLopt)" ON)
option(LEGSTIFF_BUILD_PYTHON "Build the pybind11 extension" OFF)
option(LEGSTIFF_BUILD_TESTS "Build the C++ tests and register the Python tests with ctest" OFF)
option(LEGSTIFF_BUILD_BENCHMARKS "Build the C++ benchmarks (Pinocchio's C++ library is used when found)" OFF)
option(LEGSTIFF_BUILD_FUZZERS "Build the libFuzzer targets (Clang only; scripts/run_fuzz.sh)" OFF)
option(LEGSTIFF_NATIVE "Compile for this machine's CPU (-march=native), for a benchmark beside the portable build" OFF)
if(SKBUILD)
  set(LEGSTIFF_BUILD_PYTHON ON)
endif()
if((LEGSTIFF_BUILD_PYTHON OR LEGSTIFF_BUILD_TESTS) AND NOT LEGSTIFF_BUILD_PLANNING)
  message(FATAL_ERROR "the Python module and the tests need LEGSTIFF_BUILD_PLANNING=ON")
endif()

# --- legstiff::control: the real-time core (dynamics, stance, controller, simulator). Eigen and the QP only. ---
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# eiquadprog comes as a cmeel wheel; C++ users point CMAKE_PREFIX_PATH (or eiquadprog_DIR) at its prefix.
find_package(eiquadprog CONFIG QUIET)
if(NOT eiquadprog_FOUND AND SKBUILD)
  # Inside pip's isolated build environment the wheel is a build requirement: ask that Python where it is.
  find_package(Python COMPONENTS Interpreter REQUIRED)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix'))"
    OUTPUT_VARIABLE _cmeel_prefix OUTPUT_STRIP_TRAILING_WHITESPACE)
  find_package(eiquadprog CONFIG PATHS "${_cmeel_prefix}" NO_DEFAULT_PATH)
endif()
if(NOT eiquadprog_FOUND)
  message(FATAL_ERROR "legstiff needs eiquadprog. Install the PyPI wheel into a prefix and pass it:\n"
                      "  bash scripts/install_cpp_deps.sh <prefix> && cmake ... -DCMAKE_PREFIX_PATH=<prefix>")
endif()
get_filename_component(LEGSTIFF_EIQUADPROG_PREFIX "${eiquadprog_DIR}/../../.." ABSOLUTE)
message(STATUS "legstiff: eiquadprog ${eiquadprog_VERSION} from ${LEGSTIFF_EIQUADPROG_PREFIX}")

set(LEGSTIFF_PLANNING_SOURCES planner planner_ipopt planner_nlopt urdf path_check)
file(GLOB LEGSTIFF_ALL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
set(LEGSTIFF_CONTROL_SOURCES ${LEGSTIFF_ALL_SOURCES})
set(LEGSTIFF_PLANNING_FILES)
foreach(name ${LEGSTIFF_PLANNING_SOURCES})
  list(FILTER LEGSTIFF_CONTROL_SOURCES EXCLUDE REGEX "/${name}\\.cpp$")
  list(APPEND LEGSTIFF_PLANNING_FILES ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/${name}.cpp)
endforeach()

function(legstiff_common target)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
    $<INSTALL_INTERFACE:include>)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARGV1})
endfunction()

add_library(legstiff_control STATIC ${LEGSTIFF_CONTROL_SOURCES})
add_library(legstiff::control ALIAS legstiff_control)
legstiff_common(legstiff_control control)
target_link_libraries(legstiff_control PUBLIC Eigen3::Eigen eiquadprog::eiquadprog)
find_package(Threads REQUIRED)
target_link_libraries(legstiff_control PUBLIC Threads::Threads)
if(LEGSTIFF_NATIVE)
  # PUBLIC, so every object that shares legstiff's Eigen types is built alike. Alignment stays at 16 bytes: the
  # prebuilt wheels (eiquadprog, Pinocchio) were built for SSE2, and wider AVX alignment would change the layout
  # of the fixed-size Eigen members they share with us.
  target_compile_options(legstiff_control PUBLIC -march=native)
  target_compile_definitions(legstiff_control PUBLIC EIGEN_MAX_ALIGN_BYTES=16)
  # Without AVX-512: Eigen's 8-wide packets are slower on these small matrices (measured on B1+Z1 OPTIMAL: 1.68x
  # Pinocchio's set with them, 1.41x with AVX2, 1.59x portable).
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-mno-avx512f LEGSTIFF_HAS_NO_AVX512)
  if(LEGSTIFF_HAS_NO_AVX512)
    target_compile_options(legstiff_control PUBLIC -mno-avx512f)
  endif()
endif()
set(LEGSTIFF_EXPORTED legstiff_control)

# --- legstiff::planning: offline planner (27), URDF reader, path check. ---
if(LEGSTIFF_BUILD_PLANNING)
  # Debian's packages; the exported targets name them, and legstiffConfig.cmake finds them again.
  find_package(tinyxml2 CONFIG REQUIRED)
  find_package(legstiff_NLopt REQUIRED)  # NLopt::nlopt_cxx, whatever CMake's version (cmake/Findlegstiff_NLopt.cmake)
  find_package(legstiff_Ipopt REQUIRED)
  add_library(legstiff_planning STATIC ${LEGSTIFF_PLANNING_FILES})
  add_library(legstiff::planning ALIAS legstiff_planning)
  legstiff_common(legstiff_planning planning)
  target_link_libraries(legstiff_planning PUBLIC legstiff_control
                                          PRIVATE tinyxml2::tinyxml2 NLopt::nlopt_cxx legstiff::Ipopt)
  list(APPEND LEGSTIFF_EXPORTED legstiff_planning)
endif()

if(LEGSTIFF_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB LEGSTIFF_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/python/*.cpp)
  pybind11_add_module(_core MODULE ${LEGSTIFF_BINDINGS})
  target_link_libraries(_core PRIVATE legstiff_control legstiff_planning)
  # The extension sits in site-packages/legstiff; eiquadprog's library in site-packages/cmeel.prefix/lib.
  set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib"
                                         BUILD_RPATH "${LEGSTIFF_EIQUADPROG_PREFIX}/lib")
  target_compile_definitions(_core PRIVATE LEGSTIFF_VERSION="${PROJECT_VERSION}")
  install(TARGETS _core LIBRARY DESTINATION legstiff)
endif()

if(NOT SKBUILD)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS ${LEGSTIFF_EXPORTED} EXPORT legstiffTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY cpp/include/legstiff DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT legstiffTargets NAMESPACE legstiff:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legstiff)
  set(LEGSTIFF_HAS_PLANNING ${LEGSTIFF_BUILD_PLANNING})
  configure_package_config_file(cmake/legstiffConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/legstiffConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legstiff)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/legstiffConfigVersion.cmake
                                   COMPATIBILITY SameMajorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/legstiffConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/legstiffConfigVersion.cmake
                cmake/Findlegstiff_Ipopt.cmake cmake/Findlegstiff_NLopt.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legstiff)
endif()

if(LEGSTIFF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LEGSTIFF_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(LEGSTIFF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
