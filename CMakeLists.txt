# VCSPH: LAMMPS plugin build.
#   default: against the `lammps` wheel of the running Python (22Jul2025, MPICH)
#   -DLAMMPS_DIR=<prefix> (or CMAKE_PREFIX_PATH): against an installed LAMMPS with LAMMPSConfig.cmake
cmake_minimum_required(VERSION 3.16)
project(vcsph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(VCSPH_SOURCES
  src/USER-VCSPH/vcsph_plugin.cpp
  src/USER-VCSPH/pair_vcsph.cpp
  src/USER-VCSPH/fix_vcsph.cpp
  src/USER-VCSPH/compute_vcsph_atom.cpp)

add_library(vcsphplugin MODULE ${VCSPH_SOURCES})
set_target_properties(vcsphplugin PROPERTIES PREFIX "" SUFFIX ".so")
target_include_directories(vcsphplugin PRIVATE src/USER-VCSPH)
target_compile_options(vcsphplugin PRIVATE -Wall -Wextra -Wno-unused-parameter)

set(_use_installed OFF)
if(DEFINED LAMMPS_DIR OR CMAKE_PREFIX_PATH)
  if(DEFINED LAMMPS_DIR)
    list(PREPEND CMAKE_PREFIX_PATH "${LAMMPS_DIR}")
  endif()
  find_package(LAMMPS CONFIG QUIET)
  if(TARGET LAMMPS::lammps)
    get_target_property(_loc LAMMPS::lammps LOCATION)
    if(_loc AND EXISTS "${_loc}")
      set(_use_installed ON)
    endif()
  endif()
  if(DEFINED LAMMPS_DIR AND NOT _use_installed)
    message(FATAL_ERROR "No usable LAMMPSConfig.cmake under LAMMPS_DIR=${LAMMPS_DIR}")
  endif()
endif()

if(_use_installed)
  # an installed LAMMPS brings its own MPI (any flavour) through its config
  message(STATUS "VCSPH: building against installed LAMMPS ${LAMMPS_VERSION} at ${_loc}")
  target_link_libraries(vcsphplugin PRIVATE LAMMPS::lammps)
else()
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/find_lammps_wheel.py"
    OUTPUT_VARIABLE _wheel RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "VCSPH: no `lammps` wheel in ${Python3_EXECUTABLE}: pip install \"lammps[mpi]==2025.7.22.4.0\" or pass -DLAMMPS_DIR")
  endif()
  # lines: lammps include dir, liblammps, mpich include dir, libmpi
  string(REPLACE "\n" ";" _wheel "${_wheel}")
  list(GET _wheel 0 LAMMPS_INCLUDE)
  list(GET _wheel 1 LAMMPS_LIBRARY)
  list(GET _wheel 2 MPI_INCLUDE)
  list(GET _wheel 3 MPI_LIBRARY)
  # the wheel's LAMMPSConfig.cmake is broken (prefix one folder too high): define the target here
  file(READ "${MPI_INCLUDE}/mpi.h" _mpih)
  if(NOT _mpih MATCHES "MPICH_VERSION")
    message(FATAL_ERROR "VCSPH: ${MPI_INCLUDE}/mpi.h is not MPICH's; the lammps wheel needs the mpich wheel")
  endif()
  message(STATUS "VCSPH: building against the lammps wheel: ${LAMMPS_LIBRARY}")
  add_library(vcsph_lammps SHARED IMPORTED)
  set_target_properties(vcsph_lammps PROPERTIES
    IMPORTED_LOCATION "${LAMMPS_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LAMMPS_INCLUDE};${MPI_INCLUDE}"
    INTERFACE_COMPILE_DEFINITIONS "LAMMPS_SMALLBIG")
  target_link_libraries(vcsphplugin PRIVATE vcsph_lammps "${MPI_LIBRARY}")
endif()

# scikit-build-core installs the plugin inside the Python package
if(SKBUILD)
  install(TARGETS vcsphplugin LIBRARY DESTINATION vcsph)
else()
  install(TARGETS vcsphplugin LIBRARY DESTINATION lib/vcsph)
endif()
