cmake_minimum_required(VERSION 3.18)
project(legstiff VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LEGSTIFF_BUILD_PYTHON "Build the pybind11 extension" OFF)
option(LEGSTIFF_BUILD_TESTS "Build the C++ tests and register the Python tests with ctest" OFF)
option(LEGSTIFF_BUILD_BENCHMARKS "Build the C++ benchmarks (Pinocchio's C++ library is used when found)" OFF)
if(SKBUILD)
  set(LEGSTIFF_BUILD_PYTHON ON)
endif()

# Debian packages first, so that the copies inside cmeel.prefix never shadow them.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tinyxml2 REQUIRED)
# Ipopt's pkg-config lists its static dependencies too; the shared library needs only itself.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED ipopt)
find_library(IPOPT_LIBRARY ipopt HINTS ${IPOPT_LIBRARY_DIRS} REQUIRED)
find_package(NLopt REQUIRED)
# Linked by file so that an installed legstiff never resolves them to the copies inside a cmeel prefix.
get_target_property(LEGSTIFF_TINYXML2_LIBRARY tinyxml2::tinyxml2 LOCATION)
get_target_property(LEGSTIFF_NLOPT_LIBRARY NLopt::nlopt_cxx LOCATION)

# eiquadprog comes as a cmeel wheel from PyPI; ask the Python that builds us where its prefix is.
if(LEGSTIFF_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
else()
  find_package(Python COMPONENTS Interpreter REQUIRED)
endif()
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix'))"
  OUTPUT_VARIABLE LEGSTIFF_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _cmeel_rc)
if(NOT _cmeel_rc EQUAL 0)
  message(FATAL_ERROR "legstiff needs the PyPI wheel 'eiquadprog' in ${Python_EXECUTABLE}: pip install eiquadprog")
endif()
list(APPEND CMAKE_PREFIX_PATH "${LEGSTIFF_CMEEL_PREFIX}")
find_package(eiquadprog CONFIG REQUIRED)
message(STATUS "legstiff: eiquadprog from ${LEGSTIFF_CMEEL_PREFIX}")

file(GLOB LEGSTIFF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
add_library(legstiff STATIC ${LEGSTIFF_SOURCES})
add_library(legstiff::legstiff ALIAS legstiff)
target_include_directories(legstiff PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(legstiff PUBLIC Eigen3::Eigen eiquadprog::eiquadprog
                               PRIVATE ${LEGSTIFF_TINYXML2_LIBRARY} ${IPOPT_LIBRARY} ${LEGSTIFF_NLOPT_LIBRARY})
target_include_directories(legstiff SYSTEM PRIVATE $<TARGET_PROPERTY:tinyxml2::tinyxml2,INTERFACE_INCLUDE_DIRECTORIES>
                                                  $<TARGET_PROPERTY:NLopt::nlopt_cxx,INTERFACE_INCLUDE_DIRECTORIES>)
target_include_directories(legstiff SYSTEM PRIVATE ${IPOPT_INCLUDE_DIRS})
target_compile_definitions(legstiff PRIVATE HAVE_CSTDDEF)
target_compile_options(legstiff PRIVATE -Wall -Wextra)

if(LEGSTIFF_BUILD_PYTHON)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB LEGSTIFF_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/python/*.cpp)
  pybind11_add_module(_core MODULE ${LEGSTIFF_BINDINGS})
  target_link_libraries(_core PRIVATE legstiff)
  # The extension sits in site-packages/legstiff; eiquadprog's library in site-packages/cmeel.prefix/lib.
  set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib" BUILD_RPATH "${LEGSTIFF_CMEEL_PREFIX}/lib")
  target_compile_definitions(_core PRIVATE LEGSTIFF_VERSION="${PROJECT_VERSION}")
  install(TARGETS _core LIBRARY DESTINATION legstiff)
endif()

if(NOT SKBUILD)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS legstiff EXPORT legstiffTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY cpp/include/legstiff DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT legstiffTargets NAMESPACE legstiff:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legstiff)
  configure_package_config_file(cmake/legstiffConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/legstiffConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legstiff)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/legstiffConfigVersion.cmake
                                   COMPATIBILITY SameMajorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/legstiffConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/legstiffConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legstiff)
endif()

if(LEGSTIFF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LEGSTIFF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
