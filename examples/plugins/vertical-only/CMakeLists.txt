# A collision avoidance logic plug-in built out of tree against an installed
# cafarm (docs/plugins.md):
#   cmake --install build --prefix P
#   cmake -S examples/plugins/vertical-only -B B -DCMAKE_PREFIX_PATH=P && cmake --build B
#   -> B/vertical_only.so, named by `path` in a [[logics]] table of kind = "plugin"
cmake_minimum_required(VERSION 3.25)
project(cafarm_vertical_only LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# cafarm::logic_plugin: the headers cafarm/logic_plugin.h and cafarm/logic_plugin_parameters.h, nothing else
find_package(cafarm 0.1 REQUIRED COMPONENTS logic_plugin)
add_library(vertical_only MODULE vertical_only.cpp)
target_link_libraries(vertical_only PRIVATE cafarm::logic_plugin)
# Only the entry symbol is exported (CAFARM_PLUGIN_EXPORT); no "lib" prefix.
set_target_properties(vertical_only PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Results are compared bit for bit between runs and hosts: no fused multiply-add contraction.
target_compile_options(vertical_only PRIVATE -Wall -Wextra -ffp-contract=off)
