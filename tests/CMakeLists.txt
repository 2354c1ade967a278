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

# ---- embedding, thread safety, bad input, valgrind, fuzzing (issue #7) --------
find_package(Threads REQUIRED)
target_link_libraries(check_threads PRIVATE Threads::Threads)
# Under ASan/UBSan, errors must fail the test; Check's fork mode is fine with
# ASan (each child reports its own errors), LSan checks the children too.
if(CANOPY_SANITIZE)
  set(CANOPY_SAN_ENV "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1"
      "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  foreach(t ${CANOPY_CHECK_SOURCES})
    get_filename_component(t ${t} NAME_WE)
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT ${CANOPY_SAN_ENV})
  endforeach()
  set_property(TEST cli APPEND PROPERTY ENVIRONMENT ${CANOPY_SAN_ENV})
endif()

# ---- critical loads, sweep failures (issue #3) ------------------------------
add_test(NAME cli_critical COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_critical.sh
  $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR})
# -----------------------------------------------------------------------------

# ---- batch: many scenes on several threads (issue #13) ----------------------
add_test(NAME cli_batch COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_batch.sh
  $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR})
if(CANOPY_SANITIZE)
  set_property(TEST cli_batch APPEND PROPERTY ENVIRONMENT ${CANOPY_SAN_ENV})
else()
  # Thread safety rests on the library having no mutable static state; the
  # sanitizers add writable data of their own, so only plain builds check it.
  add_test(NAME static_state COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/static_state.sh
    $<TARGET_FILE:canopy_static>)
  set_tests_properties(static_state PROPERTIES SKIP_RETURN_CODE 77)
endif()
# -----------------------------------------------------------------------------

add_test(NAME cli_bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_bad_input.sh
  $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR})
if(CANOPY_SANITIZE)
  set_property(TEST cli_bad_input APPEND PROPERTY ENVIRONMENT ${CANOPY_SAN_ENV})
else()
  # Neither an installed sanitized library nor valgrind under ASan makes sense.
  add_test(NAME embed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/embed/test_embed.sh
    ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  # memcheck replaces malloc in shared objects only: the program again, linked
  # to the shared library and the shared C library (the canopy program may be
  # wholly static, see CANOPY_STATIC_CLI)
  add_executable(canopy_memcheck ${PROJECT_SOURCE_DIR}/src/cli.c)
  target_compile_options(canopy_memcheck PRIVATE ${CANOPY_WARNINGS})
  target_link_libraries(canopy_memcheck PRIVATE canopy Threads::Threads m)
  add_test(NAME valgrind COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/valgrind.sh
    $<TARGET_FILE:canopy_memcheck> ${PROJECT_SOURCE_DIR})
  set_tests_properties(valgrind PROPERTIES SKIP_RETURN_CODE 77)
  set_tests_properties(embed PROPERTIES TIMEOUT 300)
endif()

if(CANOPY_FUZZ)
  add_subdirectory(fuzz)
endif()

# ---------------------------------------------------------------------------
# Figures (issue #5): plots/paper.sh in its reduced mode (FAST=1) draws every
# figure; the test checks each PNG (signature, IHDR size, not blank) and the
# data tables' headers. Label "figures"; run alone with `ctest -L figures`.
if(EXISTS ${PROJECT_SOURCE_DIR}/plots/paper.sh)
  add_test(NAME figures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/figures/test_figures.sh
    $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/figures)
  set_tests_properties(figures PROPERTIES LABELS figures TIMEOUT 240)
endif()
# ---------------------------------------------------------------------------
