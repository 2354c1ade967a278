# Benchmarks (issue #6). bench/run.sh runs them and regenerates docs/performance.md.
add_executable(work_precision work_precision.c)
target_compile_options(work_precision PRIVATE ${CANOPY_WARNINGS})
target_include_directories(work_precision PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(work_precision PRIVATE canopy_static ${CANOPY_SUNDIALS_LIBS} PkgConfig::INIH m)

# Random scenes (tests/random_scene.c): cold solves checked with canopy_verify.
add_executable(random_scenes random_scenes.c ${PROJECT_SOURCE_DIR}/tests/random_scene.c)
target_compile_options(random_scenes PRIVATE ${CANOPY_WARNINGS})
target_include_directories(random_scenes PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(random_scenes PRIVATE canopy_static ${CANOPY_SUNDIALS_LIBS} PkgConfig::INIH m)
