# An out-of-tree program using an installed canopy:
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=/where/canopy/is
#   cmake --build build-embed && build-embed/embed
# -DEMBED_STATIC=ON links the static library (libcanopy.a) instead.
cmake_minimum_required(VERSION 3.25)
project(canopy_embed LANGUAGES C)

option(EMBED_STATIC "Link canopy::canopy_static instead of canopy::canopy" OFF)
find_package(canopy 0.1 REQUIRED)

add_executable(embed embed.c)
set_target_properties(embed PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(embed PRIVATE -Wall -Wextra)
if(EMBED_STATIC)
  target_link_libraries(embed PRIVATE canopy::canopy_static)
else()
  target_link_libraries(embed PRIVATE canopy::canopy)
endif()
