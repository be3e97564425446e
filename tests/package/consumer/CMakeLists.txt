# A project outside the mimukit tree that uses only the installed package (tests/package).
cmake_minimum_required(VERSION 3.18)
project(mimukit_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(mimukit 0.1 REQUIRED)
message(STATUS "mimukit_DIR: ${mimukit_DIR}")
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE mimukit::smoother)
