pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)

# Each tests/check_<module>.c is one Check suite and one ctest test.
function(canopy_check name)
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE ${CANOPY_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE canopy_static ${CANOPY_SUNDIALS_LIBS} PkgConfig::INIH
    PkgConfig::CHECK m)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CK_FORK=yes;CANOPY_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

file(GLOB CANOPY_CHECK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/check_*.c)
foreach(src ${CANOPY_CHECK_SOURCES})
  get_filename_component(t ${src} NAME_WE)
  canopy_check(${t})
endforeach()

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh
  $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR})
