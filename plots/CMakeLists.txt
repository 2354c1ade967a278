# The paper's figures (plots/paper.sh): `cmake --build build --target figures`
# writes out/data/*.dat and out/figures/fig03.png ... fig14.png under the source
# tree. FORMAT=svg|pdf and FAST=1 in the environment are passed through.
find_program(CANOPY_GNUPLOT gnuplot)
if(NOT CANOPY_GNUPLOT)
  message(STATUS "gnuplot not found: the `figures` target will fail (bash .ci/deps.sh)")
endif()
add_custom_target(figures
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paper.sh $<TARGET_FILE:canopy_cli> ${PROJECT_SOURCE_DIR}/out
  DEPENDS canopy_cli
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  USES_TERMINAL
  COMMENT "Drawing the paper's figures into ${PROJECT_SOURCE_DIR}/out/figures"
  VERBATIM)

# Taylor's limit of a flat canopy for plots/taylor_limit.gp and
# plots/diameter_ratio.gp (tests/taylor.h; none of the library's code).
add_executable(canopy_taylor taylor.c)
target_include_directories(canopy_taylor PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(canopy_taylor PRIVATE ${CANOPY_WARNINGS})
target_link_libraries(canopy_taylor PRIVATE m)
add_dependencies(figures canopy_taylor)
