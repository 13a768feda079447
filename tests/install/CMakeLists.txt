# A project outside lfm that uses its installed CMake package, as another renderer's test
# suite would: find_package(lfm), link lfm::raster and lfm::ref. Built by install_check.cmake.
cmake_minimum_required(VERSION 3.25)
project(lfm_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(lfm REQUIRED)
add_executable(consumer_raster consumer_raster.cpp)
target_link_libraries(consumer_raster PRIVATE lfm::raster)
add_executable(consumer_ref consumer_ref.cpp)
target_link_libraries(consumer_ref PRIVATE lfm::ref)
