# An application outside the tree, built against the INSTALLED backdrive package.
cmake_minimum_required(VERSION 3.25)
project(backdrive_install_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(backdrive REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE backdrive::backdrive)
target_compile_options(consumer PRIVATE -Wall -Wextra -Werror)
