find_package(benchmark REQUIRED)
find_package(Python COMPONENTS Interpreter REQUIRED)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.distribution('example-robot-data').locate_file('cmeel.prefix/share/example-robot-data/robots/b1_description/urdf/b1-z1.urdf'))"
  OUTPUT_VARIABLE LEGSTIFF_B1_Z1_URDF OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)

# Pinocchio's C++ library, from the pin wheel, is the reference measured in the same run.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import importlib.metadata as m; print(m.distribution('libpinocchio').locate_file('cmeel.prefix'))"
  OUTPUT_VARIABLE LEGSTIFF_PIN_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(LEGSTIFF_PIN_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${LEGSTIFF_PIN_PREFIX}")
  find_package(pinocchio CONFIG QUIET)
endif()

if(pinocchio_FOUND)
  # Apart from legstiff's targets, so it keeps the wheel's portable flags in a LEGSTIFF_NATIVE build.
  add_library(legstiff_pinocchio_set STATIC pinocchio_set.cpp)
  target_compile_definitions(legstiff_pinocchio_set PUBLIC LEGSTIFF_WITH_PINOCCHIO)
  target_link_libraries(legstiff_pinocchio_set PUBLIC pinocchio::pinocchio_parsers pinocchio::pinocchio_default)
endif()

function(legstiff_benchmark name)
  add_executable(${name} ${name}.cpp)
  set_property(GLOBAL APPEND PROPERTY LEGSTIFF_BENCHMARK_NAMES ${name})
  target_link_libraries(${name} PRIVATE legstiff_planning benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE LEGSTIFF_B1_Z1_URDF="${LEGSTIFF_B1_Z1_URDF}")
  if(pinocchio_FOUND)
    target_link_libraries(${name} PRIVATE legstiff_pinocchio_set)
    set_target_properties(${name} PROPERTIES BUILD_RPATH "${LEGSTIFF_PIN_PREFIX}/lib")
  endif()
endfunction()

file(GLOB LEGSTIFF_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
list(FILTER LEGSTIFF_BENCHES EXCLUDE REGEX "bench_tsid\\.cpp$")
foreach(src ${LEGSTIFF_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  legstiff_benchmark(${name})
endforeach()

# TSID's full loop beside ours, opt-in: scripts/run_benchmarks.sh --with-tsid puts PyPI's libtsid into a cached
# prefix and passes it here.
if(LEGSTIFF_TSID_PREFIX AND pinocchio_FOUND)
  list(APPEND CMAKE_PREFIX_PATH "${LEGSTIFF_TSID_PREFIX}")
  find_package(tsid CONFIG REQUIRED)
  legstiff_benchmark(bench_tsid)
  target_link_libraries(bench_tsid PRIVATE tsid::tsid)
  # RPATH, not RUNPATH: libtsid finds its own dependencies (in the pin prefix) through it too.
  target_link_options(bench_tsid PRIVATE -Wl,--disable-new-dtags)
  set_target_properties(bench_tsid PROPERTIES BUILD_RPATH "${LEGSTIFF_PIN_PREFIX}/lib;${LEGSTIFF_TSID_PREFIX}/lib")
endif()

# The benchmarks this configure builds, one per line, for scripts/run_benchmarks.sh: a binary left in the build
# tree by an earlier configure (bench_tsid from a --with-tsid run) is not run against a stale library.
get_property(LEGSTIFF_BENCHMARK_NAMES GLOBAL PROPERTY LEGSTIFF_BENCHMARK_NAMES)
list(JOIN LEGSTIFF_BENCHMARK_NAMES "\n" LEGSTIFF_BENCHMARK_LINES)
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/benchmarks.txt" "${LEGSTIFF_BENCHMARK_LINES}\n")
