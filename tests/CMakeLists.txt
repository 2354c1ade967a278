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

foreach(t check_scene check_solver)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.c)
    canopy_check(${t})
  endif()
endforeach()

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh
  $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR})
