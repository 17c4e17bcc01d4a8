# A program built against an installed cafarm (cmake --install build --prefix P):
#   cmake -S examples/out-of-tree -B oot -DCMAKE_PREFIX_PATH=P && cmake --build oot
#   oot/one_job 17 CAS-30-500      # runs one job and prints its canonical result
cmake_minimum_required(VERSION 3.25)
project(cafarm_out_of_tree LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(cafarm 0.1 REQUIRED)
add_executable(one_job one_job.cpp)
target_link_libraries(one_job PRIVATE cafarm::sim)
