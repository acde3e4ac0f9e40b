# The C++-only install, as an embedding user does it, with no Python at configure, build or run time:
# eiquadprog into a prefix (pip only unpacks its wheel), legstiff built and installed into the same prefix,
# the prefix moved elsewhere (it must be relocatable), then examples/cpp built with CMAKE_PREFIX_PATH alone and run.
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
  set(out "${out}" PARENT_SCOPE)
endfunction()
set(no_python -DCMAKE_DISABLE_FIND_PACKAGE_Python=ON -DCMAKE_DISABLE_FIND_PACKAGE_Python3=ON
              -DCMAKE_DISABLE_FIND_PACKAGE_PythonInterp=ON)
run(${CMAKE_COMMAND} -E env PYTHON=${PIP_PYTHON} bash ${SOURCE_DIR}/scripts/install_cpp_deps.sh ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/lib -G ${GENERATOR} ${no_python}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/lib --target install -j2)
file(RENAME ${WORK_DIR}/prefix ${WORK_DIR}/moved)
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/cpp -B ${WORK_DIR}/example -G ${GENERATOR} ${no_python}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/moved)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/example)
# The library and the installed package configured again by Debian's CMake, when the build's is another: the
# configure alone, which is where a CMake version's different choice of a dependency's config shows.
if(DEBIAN_CMAKE AND NOT DEBIAN_CMAKE STREQUAL CMAKE_COMMAND)
  run(${DEBIAN_CMAKE} --version)
  run(${DEBIAN_CMAKE} -S ${SOURCE_DIR} -B ${WORK_DIR}/lib_debian_cmake -G ${GENERATOR} ${no_python}
      -DCMAKE_PREFIX_PATH=${WORK_DIR}/moved)
  run(${DEBIAN_CMAKE} -S ${SOURCE_DIR}/examples/cpp -B ${WORK_DIR}/example_debian_cmake -G ${GENERATOR} ${no_python}
      -DCMAKE_PREFIX_PATH=${WORK_DIR}/moved)
endif()
run(${WORK_DIR}/example/control_loop)
run(${WORK_DIR}/example/realtime_loop --duration 2)
# A reference beyond the torque limits: the loop must see RELAXED ticks, and no FAILED one.
run(${WORK_DIR}/example/realtime_loop --duration 2 --overreach)
string(FIND "${out}" "\"RELAXED\"" relaxed_at)
if(relaxed_at EQUAL -1)
  message(FATAL_ERROR "realtime_loop --overreach reported no RELAXED tick:\n${out}")
endif()
# Torque limits too small to hold the robot up: every tick FAILED, and the watchdog must stop the loop on its 50th
# (50 ms in a row at 1 kHz), with exit status 1.
execute_process(COMMAND ${WORK_DIR}/example/realtime_loop --duration 2 --starve RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(FIND "${out}" "\"watchdog_trip\": \"unsafe_run\"" trip_at)
string(FIND "${out}" "\"FAILED\": {\"count\": 50," failed_at)
if(NOT rc EQUAL 1 OR trip_at EQUAL -1 OR failed_at EQUAL -1)
  message(FATAL_ERROR "realtime_loop --starve: the watchdog did not stop the loop on its 50th FAILED tick "
                      "(exit ${rc}):\n${out}\n${err}")
endif()
message(STATUS "${out}\n${err}")
run(${WORK_DIR}/example/urdf_info ${B1_Z1_URDF})
