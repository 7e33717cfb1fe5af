# A C++ project outside morpho's tree that uses the installed library
# through find_package(morpho) (and so its headers' extern "C" guards).
cmake_minimum_required(VERSION 3.25)
project(morpho_consumer LANGUAGES CXX)
find_package(morpho 0.2 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE morpho::morpho)
