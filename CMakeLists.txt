cmake_minimum_required(VERSION 3.25)
project(canopy VERSION 0.1.0 LANGUAGES C)

option(CANOPY_BUILD_TESTS "Build the Check test suite" ON)
option(CANOPY_BUILD_BENCH "Build the benchmarks" ON)
option(CANOPY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CANOPY_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
set(CANOPY_STATIC_CLI AUTO CACHE STRING
  "Link the canopy program statically against SUNDIALS and inih (and the C library where it can): AUTO (where their archives exist), ON or OFF")
set_property(CACHE CANOPY_STATIC_CLI PROPERTY STRINGS AUTO ON OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
find_package(SUNDIALS REQUIRED)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

# SUNDIALS 6.x exports SUNDIALS::cvode_shared etc.; 7.x also SUNDIALS::cvode.
set(CANOPY_SUNDIALS_LIBS)
# sunnonlinsolfixedpoint: CVODE's fixed-point nonlinear solver (SUNNonlinSol_FixedPoint);
# Debian's libsundials_cvode happens to contain it, other builds need it named.
foreach(comp cvode kinsol nvecserial sunmatrixdense sunmatrixband sunlinsoldense sunlinsolband
    sunnonlinsolfixedpoint)
  if(TARGET SUNDIALS::${comp})
    list(APPEND CANOPY_SUNDIALS_LIBS SUNDIALS::${comp})
  elseif(TARGET SUNDIALS::${comp}_shared)
    list(APPEND CANOPY_SUNDIALS_LIBS SUNDIALS::${comp}_shared)
  else()
    message(FATAL_ERROR "SUNDIALS component ${comp} not found")
  endif()
endforeach()
if(TARGET SUNDIALS::core)
  list(APPEND CANOPY_SUNDIALS_LIBS SUNDIALS::core)
endif()

set(CANOPY_WARNINGS -Wall -Wextra -Wshadow -Wpointer-arith -Wcast-qual -Wstrict-prototypes
    -Wmissing-prototypes -Wformat=2 -Wundef)
if(CANOPY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CANOPY_SOURCES
  src/error.c src/geometry.c src/material.c src/pressure.c src/scene.c
  src/meridian.c src/newton.c src/bc.c src/apex.c src/solution.c src/shooting.c src/continuation.c
  src/solver.c src/results.c src/march.c src/critical.c src/vector.c
  src/verify.c)
# CVODE's cost is its vector operations on 4 or 16 numbers (src/vector.c): GCC's
# -O2 cost model leaves their loops scalar; its -O3 model vectorizes them with
# run-time alias checks, the same results to the bit and ~15 % less time a shot.
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/vector.c PROPERTIES COMPILE_OPTIONS -fvect-cost-model=dynamic)
endif()

function(canopy_library name type)
  add_library(${name} ${type} ${CANOPY_SOURCES})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${name} PRIVATE ${CANOPY_WARNINGS})
  target_link_libraries(${name} PRIVATE ${CANOPY_SUNDIALS_LIBS} PkgConfig::INIH m)
  set_target_properties(${name} PROPERTIES OUTPUT_NAME canopy C_VISIBILITY_PRESET default
    POSITION_INDEPENDENT_CODE ON)
endfunction()

canopy_library(canopy SHARED)
set_target_properties(canopy PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
canopy_library(canopy_static STATIC)
add_library(canopy::canopy ALIAS canopy)

add_executable(canopy_cli src/cli.c)
set_target_properties(canopy_cli PROPERTIES OUTPUT_NAME canopy)
target_compile_options(canopy_cli PRIVATE ${CANOPY_WARNINGS})
find_package(Threads REQUIRED)
# Loading the shared libraries costs a process about 1 ms of a ~6 ms solve
# (0.8 ms measured at P = 1), so by default the program links the static
# archives where they exist (Debian ships them: libsundials-dev, libinih-dev);
# the library itself stays shared.
set(CANOPY_CLI_STATIC_LIBS)
if(CANOPY_STATIC_CLI STREQUAL "AUTO" OR CANOPY_STATIC_CLI)
  set(missing)
  foreach(lib ${CANOPY_SUNDIALS_LIBS})
    string(REGEX REPLACE "_shared$" "" lib ${lib})
    if(TARGET ${lib}_static)
      list(APPEND CANOPY_CLI_STATIC_LIBS ${lib}_static)
    else()
      list(APPEND missing ${lib}_static)
    endif()
  endforeach()
  find_library(CANOPY_INIH_STATIC NAMES libinih.a)
  if(NOT CANOPY_INIH_STATIC)
    list(APPEND missing libinih.a)
  endif()
  if(missing)
    if(NOT CANOPY_STATIC_CLI STREQUAL "AUTO")
      message(FATAL_ERROR "CANOPY_STATIC_CLI: ${missing} not found")
    endif()
    message(STATUS "canopy program: shared SUNDIALS and inih (${missing} not found)")
    set(CANOPY_CLI_STATIC_LIBS)
  else()
    list(APPEND CANOPY_CLI_STATIC_LIBS ${CANOPY_INIH_STATIC})
  endif()
endif()
# Where the C library links statically too (Debian: libc6-dev), the program is
# wholly static: the dynamic loader's relocation of libc and libm is another
# ~1 ms of a process (canopy --help 1.9 -> 1.1 ms, a solve at P = 1 5.6 -> 4.5
# ms CPU). Not with the sanitizers, which need the shared run-time.
if(CANOPY_CLI_STATIC_LIBS AND NOT CANOPY_SANITIZE)
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -static)
  set(CMAKE_REQUIRED_LIBRARIES m Threads::Threads)
  check_c_source_compiles("#include <math.h>
#include <pthread.h>
int main(int argc, char **argv) { (void)argv; return (int)cos(argc) + (pthread_self() == 0); }"
    CANOPY_CLI_FULLY_STATIC)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  unset(CMAKE_REQUIRED_LIBRARIES)
endif()
if(CANOPY_CLI_STATIC_LIBS AND CANOPY_CLI_FULLY_STATIC)
  # the archives as files: their targets also bring shared libraries along
  # (canopy_static its SUNDIALS, Debian's SUNDIALS::cvode_static and others
  # the shared matrix modules), which a static link cannot take
  set(files $<TARGET_FILE:canopy_static>)
  foreach(lib ${CANOPY_CLI_STATIC_LIBS})
    if(TARGET ${lib})
      set(lib $<TARGET_FILE:${lib}>)
    endif()
    list(APPEND files ${lib})
  endforeach()
  add_dependencies(canopy_cli canopy_static)
  target_include_directories(canopy_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(canopy_cli PRIVATE ${files} Threads::Threads m)
  target_link_options(canopy_cli PRIVATE -static)
  set_target_properties(canopy_cli PROPERTIES SKIP_BUILD_RPATH ON) # no loader to read one
elseif(CANOPY_CLI_STATIC_LIBS)
  # the static library's own (shared) SUNDIALS dependencies follow on the link
  # line; with nothing left to resolve, --as-needed keeps them out
  target_link_libraries(canopy_cli PRIVATE canopy_static ${CANOPY_CLI_STATIC_LIBS}
    Threads::Threads m)
  target_link_options(canopy_cli PRIVATE LINKER:--as-needed)
else()
  target_link_libraries(canopy_cli PRIVATE canopy Threads::Threads m)
endif()

if(CANOPY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # check_random (picked up by the glob in tests/) also needs the generator.
  target_sources(check_random PRIVATE tests/random_scene.c)
endif()
if(CANOPY_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plots/CMakeLists.txt)
  add_subdirectory(plots)
endif()

# ---- install: header, libraries, CLI, CMake package, pkg-config file ----------
# find_package(canopy) gives canopy::canopy (shared) and canopy::canopy_static;
# the static library's private SUNDIALS and inih dependencies are found again
# by canopyConfig.cmake. canopy.pc is relocatable (paths relative to its own
# directory), so `cmake --install build --prefix DIR` yields a working file.
include(CMakePackageConfigHelpers)
set(CANOPY_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/canopy)
set_target_properties(canopy_static PROPERTIES EXPORT_NAME canopy_static)
set_target_properties(canopy_cli PROPERTIES EXPORT_NAME cli)
# The installed CLI finds the installed shared library wherever the prefix is.
file(RELATIVE_PATH CANOPY_BIN_TO_LIB /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
if(NOT IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}" AND NOT IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}"
    AND NOT (CANOPY_CLI_STATIC_LIBS AND CANOPY_CLI_FULLY_STATIC))
  set_target_properties(canopy_cli PROPERTIES INSTALL_RPATH "$ORIGIN/${CANOPY_BIN_TO_LIB}")
endif()
install(TARGETS canopy canopy_static canopy_cli EXPORT canopyTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/canopy.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT canopyTargets NAMESPACE canopy:: DESTINATION ${CANOPY_CMAKEDIR})
configure_package_config_file(src/canopyConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/canopyConfig.cmake INSTALL_DESTINATION ${CANOPY_CMAKEDIR})
# 0.x: minor versions may break the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/canopyConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/canopyConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/canopyConfigVersion.cmake DESTINATION ${CANOPY_CMAKEDIR})
# canopy.pc: ${pcfiledir}-relative unless a directory was given as an absolute path.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(CANOPY_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(CANOPY_PC_LIBDIR "${CMAKE_INSTALL_FULL_LIBDIR}")
  set(CANOPY_PC_INCLUDEDIR "${CMAKE_INSTALL_FULL_INCLUDEDIR}")
else()
  file(RELATIVE_PATH CANOPY_PC_UP /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
  string(REGEX REPLACE "/$" "" CANOPY_PC_UP "${CANOPY_PC_UP}")
  set(CANOPY_PC_PREFIX "\${pcfiledir}/${CANOPY_PC_UP}")
  set(CANOPY_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
  set(CANOPY_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(src/canopy.pc.in ${CMAKE_CURRENT_BINARY_DIR}/canopy.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/canopy.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
