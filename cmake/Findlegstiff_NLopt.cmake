# Finds NLopt's C++ build as the imported target NLopt::nlopt_cxx (Debian libnlopt-cxx-dev).
# Debian installs the C build's CMake config (lib/<arch>/cmake/nlopt) beside the C++ build's (.../cmake/nlopt_cxx),
# both as the package NLopt, and which one a plain find_package(NLopt) takes depends on CMake's version: Debian 12's
# CMake 3.25 takes the C one, which defines no NLopt::nlopt_cxx. So the C++ one is asked for by its directory name
# (NAMES sets the directories searched, CONFIGS the file).
if(NOT TARGET NLopt::nlopt_cxx)
  find_package(NLopt CONFIG QUIET NAMES nlopt_cxx CONFIGS NLoptConfig.cmake)
endif()
if(NOT TARGET NLopt::nlopt_cxx)
  find_package(NLopt CONFIG QUIET)  # a single NLopt config that has the C++ target (not Debian's layout)
endif()
if(TARGET NLopt::nlopt_cxx)
  set(legstiff_NLopt_TARGET NLopt::nlopt_cxx)
endif()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(legstiff_NLopt
  REQUIRED_VARS legstiff_NLopt_TARGET
  REASON_FAILURE_MESSAGE "NLopt's C++ build (the target NLopt::nlopt_cxx, from Debian's libnlopt-cxx-dev)")
