# Built by the test suite against the *installed* ratbody package (tests/install_example.cmake).
cmake_minimum_required(VERSION 3.25)
project(link_against_install LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ratbody REQUIRED)
add_executable(link_against_install main.cpp)
target_link_libraries(link_against_install PRIVATE ratbody::ratbody)
