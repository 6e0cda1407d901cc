# A downstream project that uses an installed magcal through find_package.
cmake_minimum_required(VERSION 3.22)
project(magcal_consumer LANGUAGES C CXX)
find_package(magcal REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE magcal::magcal)
