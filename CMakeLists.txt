# VCSPH: LAMMPS plugin build.
#   default: against the `lammps` wheel of the running Python (22Jul2025, MPICH)
#   -DLAMMPS_DIR=<prefix> (or CMAKE_PREFIX_PATH): against an installed LAMMPS with LAMMPSConfig.cmake
#   -DLAMMPS_SOURCE_DIR=<lammps>/src: with an install older than 2022 (no fmt headers installed)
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
  src/USER-VCSPH/fix_vcsph_checks.cpp
  src/USER-VCSPH/compute_vcsph_atom.cpp)

add_library(vcsphplugin MODULE ${VCSPH_SOURCES})
set_target_properties(vcsphplugin PROPERTIES PREFIX "" SUFFIX ".so")
target_include_directories(vcsphplugin PRIVATE src/USER-VCSPH)
target_compile_options(vcsphplugin PRIVATE -Wall -Wextra -Wno-unused-parameter)

set(_use_installed OFF)
# CMAKE_PREFIX_PATH: take a LAMMPSConfig.cmake found there, except the wheel's broken one
# (scikit-build-core puts site-packages on the prefix path)
if(NOT DEFINED LAMMPS_DIR)
  foreach(_p IN LISTS CMAKE_PREFIX_PATH)
    foreach(_sub lib/cmake/LAMMPS lib64/cmake/LAMMPS)
      if(EXISTS "${_p}/${_sub}/LAMMPSConfig.cmake" AND NOT "${_p}" MATCHES "site-packages")
        set(LAMMPS_DIR "${_p}")
      endif()
    endforeach()
  endforeach()
endif()
if(DEFINED LAMMPS_DIR AND LAMMPS_DIR AND NOT LAMMPS_DIR MATCHES "site-packages")
  find_package(LAMMPS CONFIG REQUIRED PATHS "${LAMMPS_DIR}" NO_DEFAULT_PATH)
  get_target_property(_loc LAMMPS::lammps LOCATION)
  if(NOT (_loc AND EXISTS "${_loc}"))
    message(FATAL_ERROR "LAMMPS::lammps from LAMMPS_DIR=${LAMMPS_DIR} points to a missing library")
  endif()
  set(_use_installed ON)
endif()

if(_use_installed)
  # an installed LAMMPS brings its own MPI (any flavour) through its config; FindMPI takes the
  # first mpicxx on PATH, so check that it is the MPI liblammps was linked with (a different
  # mpi.h breaks the ABI silently)
  message(STATUS "VCSPH: building against installed LAMMPS ${LAMMPS_VERSION} at ${_loc}")
  target_link_libraries(vcsphplugin PRIVATE LAMMPS::lammps)
  # installs of LAMMPS before 2022 (29Sep2021) leave out the bundled fmt headers that their
  # utils.h includes: take them from that version's source tree, -DLAMMPS_SOURCE_DIR=<lammps>/src
  get_target_property(_inc LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
  set(_fmt OFF)
  foreach(_d IN LISTS _inc)
    if(EXISTS "${_d}/fmt/format.h" OR EXISTS "${_d}/lammps/fmt/format.h")
      set(_fmt ON)
    endif()
  endforeach()
  # the comm API (and utils::logical) changed in 2Jun2022 (vcsph_compat.h)
  if(LAMMPS_VERSION AND LAMMPS_VERSION VERSION_LESS 20220602)
    target_compile_definitions(vcsphplugin PRIVATE VCSPH_LAMMPS_2021)
  endif()
  if(LAMMPS_SOURCE_DIR)
    if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/fmt/format.h")
      message(FATAL_ERROR "VCSPH: LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} has no fmt/format.h; give the src folder of that LAMMPS version")
    endif()
    target_include_directories(vcsphplugin PRIVATE "${LAMMPS_SOURCE_DIR}")
  elseif(NOT _fmt)
    message(FATAL_ERROR "VCSPH: the LAMMPS install at ${LAMMPS_DIR} has no fmt headers (installs before "
            "2022 leave them out); pass -DLAMMPS_SOURCE_DIR=<that LAMMPS's source>/src")
  endif()
  find_program(_readelf readelf)
  if(_readelf AND MPI_CXX_LIBRARIES)
    execute_process(COMMAND ${_readelf} -d ${_loc} OUTPUT_VARIABLE _dyn ERROR_QUIET)
    string(REGEX MATCH "libmpi\\.so\\.[0-9]+" _need "${_dyn}")
    if(_need)
      set(_match OFF)
      foreach(_lib IN LISTS MPI_CXX_LIBRARIES)
        get_filename_component(_real "${_lib}" REALPATH)
        get_filename_component(_name "${_real}" NAME)
        if(_name MATCHES "^${_need}")
          set(_match ON)
        endif()
      endforeach()
      if(NOT _match)
        message(FATAL_ERROR "VCSPH: liblammps needs ${_need} but CMake found MPI ${MPI_CXX_LIBRARIES}; "
                "put the mpicxx of that LAMMPS's MPI first on PATH or pass -DMPI_CXX_COMPILER=...")
      endif()
    endif()
  endif()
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
