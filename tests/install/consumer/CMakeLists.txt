# A C++ user of an installed satdem (ctest Install.FindPackage).
cmake_minimum_required(VERSION 3.20)
project(satdem_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(satdem 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE satdem::campaign)
