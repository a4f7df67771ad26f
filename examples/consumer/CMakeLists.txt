# A project that uses an installed mvp through find_package (CI builds it against the install
# prefix to prove the package works).
cmake_minimum_required(VERSION 3.21)
project(mvp_consumer LANGUAGES CXX)
find_package(mvp 0.1 CONFIG REQUIRED)
add_executable(consumer ../readme_example.cpp)
target_link_libraries(consumer PRIVATE mvp::mvp)
