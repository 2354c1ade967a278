# libFuzzer targets (-DCANOPY_FUZZ=ON, clang only). fuzz_scene links the
# scene parser alone (scene.c, error.c): no solver code is reachable.
#   fuzz_scene_corpus (ctest): replays the seed corpus once.
#   fuzz (cmake --build B --target fuzz): a bounded run of CANOPY_FUZZ_SECONDS
#   (default 60) that grows B/fuzz-corpus and leaves any crash as B/crash-*.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CANOPY_FUZZ needs clang (-DCMAKE_C_COMPILER=clang); found ${CMAKE_C_COMPILER_ID}")
endif()
set(CANOPY_FUZZ_SECONDS 60 CACHE STRING "Length of the `fuzz` target's run, in seconds")

add_executable(fuzz_scene fuzz_scene.c ${PROJECT_SOURCE_DIR}/src/scene.c
  ${PROJECT_SOURCE_DIR}/src/error.c)
target_include_directories(fuzz_scene PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_compile_options(fuzz_scene PRIVATE ${CANOPY_WARNINGS}
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_scene PRIVATE PkgConfig::INIH m)

set(CANOPY_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
add_test(NAME fuzz_scene_corpus COMMAND fuzz_scene -runs=0 ${CANOPY_FUZZ_CORPUS})
add_custom_target(fuzz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/fuzz-corpus
  COMMAND fuzz_scene -max_total_time=${CANOPY_FUZZ_SECONDS} -timeout=5 -rss_limit_mb=2048
    -dict=${CMAKE_CURRENT_SOURCE_DIR}/scene.dict -artifact_prefix=${PROJECT_BINARY_DIR}/
    -print_final_stats=1 ${PROJECT_BINARY_DIR}/fuzz-corpus ${CANOPY_FUZZ_CORPUS}
  DEPENDS fuzz_scene USES_TERMINAL
  COMMENT "Fuzzing the scene parser for ${CANOPY_FUZZ_SECONDS} s")
