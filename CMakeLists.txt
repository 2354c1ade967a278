cmake_minimum_required(VERSION 3.25)
project(canopy VERSION 0.1.0 LANGUAGES C)

option(CANOPY_BUILD_TESTS "Build the Check test suite" ON)
option(CANOPY_BUILD_BENCH "Build the benchmarks" ON)
option(CANOPY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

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
foreach(comp cvode kinsol nvecserial sunmatrixdense sunmatrixband sunlinsoldense sunlinsolband)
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
  src/meridian.c src/newton.c src/shoot.c src/profile.c src/march.c)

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
target_link_libraries(canopy_cli PRIVATE canopy m)

if(CANOPY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CANOPY_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plots/CMakeLists.txt)
  add_subdirectory(plots)
endif()

install(TARGETS canopy canopy_static canopy_cli EXPORT canopyTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/canopy.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
