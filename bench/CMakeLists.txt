# Benchmarks (issue #6). bench/run.sh runs them and regenerates docs/performance.md.
add_executable(work_precision work_precision.c)
target_compile_options(work_precision PRIVATE ${CANOPY_WARNINGS})
target_include_directories(work_precision PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(work_precision PRIVATE canopy_static ${CANOPY_SUNDIALS_LIBS} PkgConfig::INIH m)
