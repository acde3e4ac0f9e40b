# Finds Ipopt's shared library and headers (Debian coinor-libipopt-dev) as the imported target legstiff::Ipopt.
# Ipopt's pkg-config file lists its static dependencies too; the shared library needs only itself.
find_path(legstiff_Ipopt_INCLUDE_DIR IpTNLP.hpp PATH_SUFFIXES coin coin-or)
find_library(legstiff_Ipopt_LIBRARY ipopt)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(legstiff_Ipopt REQUIRED_VARS legstiff_Ipopt_LIBRARY legstiff_Ipopt_INCLUDE_DIR)
if(legstiff_Ipopt_FOUND AND NOT TARGET legstiff::Ipopt)
  add_library(legstiff::Ipopt UNKNOWN IMPORTED)
  # HAVE_CSTDDEF: Ipopt 3.11's headers need it to include <cstddef>.
  set_target_properties(legstiff::Ipopt PROPERTIES IMPORTED_LOCATION "${legstiff_Ipopt_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${legstiff_Ipopt_INCLUDE_DIR}"
                        INTERFACE_COMPILE_DEFINITIONS HAVE_CSTDDEF)
endif()
