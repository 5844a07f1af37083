# SPDX-License-Identifier: BSD-3-Clause
# A project outside the pcl_ext tree that uses an installed pcl_ext the way users do.
# Build: cmake -S test/consumer -B <dir> -DCMAKE_PREFIX_PATH=<pcl_ext install prefix>
cmake_minimum_required(VERSION 3.16)
project(pcl_ext_consumer LANGUAGES C CXX) # C: pcl_ext's config finds PCL io, whose VTK needs MPI::MPI_C

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(pcl_ext REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE pcl_ext::surface pcl_ext::io)
