# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.16)
project(pcl_ext VERSION 0.1.0 LANGUAGES C CXX)  # C: Debian's VTK pulls in MPI::MPI_C

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PCL_EXT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PCL_EXT_BUILD_APPS "Build the apps: pcd_to_mesh, sample_mesh (and mesh_viewer with PCL_EXT_WITH_VIEWER)" ON)
option(PCL_EXT_BUILD_BENCH "Build the benchmark harness" ON)
option(PCL_EXT_WITH_VIEWER "Build the viewer (pcd_to_mesh -view/-screenshot, mesh_viewer): needs PCL visualization, VTK rendering, X11" ON)
option(PCL_EXT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test.sh's second stage)" OFF)
option(PCL_EXT_FUZZ "Build the libFuzzer targets of the readers (clang; scripts/fuzz.sh)" OFF)
if(PCL_EXT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PCL_EXT_FUZZ needs clang (libFuzzer): CXX=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(PCL_EXT_SANITIZE)
  # EIGEN_MALLOC_ALREADY_ALIGNED=1: under ASan Eigen stops assuming malloc is 16-byte aligned and
  # wraps its allocations; libpcl (not instrumented, built without that) then frees memory it did
  # not allocate, a false report in MovingLeastSquares. Every translation unit must agree.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Order matters: TBB before OpenVDB, and both before PCL/VTK (see doc/ARCHITECTURE.md).
find_package(TBB CONFIG REQUIRED)
# Debian ships OpenVDB's FindOpenVDB.cmake (no package config) under <prefix>/lib/<arch>/cmake/OpenVDB.
# Searched under the prefixes CMake knows; PCL_EXT_OPENVDB_MODULE_DIR overrides the search.
set(_pcl_ext_vdb_hints)
foreach(_prefix IN LISTS CMAKE_PREFIX_PATH CMAKE_SYSTEM_PREFIX_PATH)
  list(APPEND _pcl_ext_vdb_hints ${_prefix}/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB
       ${_prefix}/lib/cmake/OpenVDB ${_prefix}/lib64/cmake/OpenVDB ${_prefix}/share/OpenVDB/cmake)
endforeach()
find_path(PCL_EXT_OPENVDB_MODULE_DIR FindOpenVDB.cmake HINTS ${_pcl_ext_vdb_hints}
          DOC "Directory holding OpenVDB's FindOpenVDB.cmake")
if(PCL_EXT_OPENVDB_MODULE_DIR)
  list(APPEND CMAKE_MODULE_PATH ${PCL_EXT_OPENVDB_MODULE_DIR})
endif()
# Debian's FindOpenVDB.cmake sets BUILD_SHARED_LIBS ON in the caller's scope: keep ours.
set(_pcl_ext_shared_libs ${BUILD_SHARED_LIBS})
find_package(OpenVDB REQUIRED)
set(BUILD_SHARED_LIBS ${_pcl_ext_shared_libs})
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# nanoflann (header-only, libnanoflann-dev): the methods' kd-tree (include/pcl_ext/geometry/point_index.h).
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common search kdtree features io surface)

include(GNUInstallDirs)
set(PCL_EXT_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# One installed library of the project: pcl_ext_<name> (alias and export name pcl_ext::<name>) with
# the public include/ tree, src/ for the private headers beside the sources, and the warnings.
function(pcl_ext_add_library name)
  add_library(pcl_ext_${name} ${ARGN})
  add_library(pcl_ext::${name} ALIAS pcl_ext_${name})
  set_target_properties(pcl_ext_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(pcl_ext_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_include_directories(pcl_ext_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(pcl_ext_${name} PRIVATE ${PCL_EXT_WARNINGS})
endfunction()

# ---- numerics: PCL-free building blocks (no PCL include path on purpose) ----
pcl_ext_add_library(numerics
  src/core/types.cpp
  src/core/memory.cpp
  src/geometry/point_statistics.cpp
  src/geometry/point_index.cpp
  src/geometry/resolution_choice.cpp
  src/geometry/mesh_topology.cpp
  src/geometry/mesh_fairing.cpp
  src/geometry/winding_number.cpp
  src/geometry/mesh_sampling.cpp
  src/geometry/triangle_distance.cpp
  src/geometry/vertex_welding.cpp
  src/geometry/mesh_metrics.cpp
  src/geometry/sample_coverage.cpp
  src/grid/implicit_field.cpp
  src/grid/field_boolean.cpp
  src/grid/handle_carving.cpp
  src/grid/vertex_projection.cpp
  src/level_set_pde/rbf_distance.cpp
  src/level_set_pde/co_volume.cpp
  src/level_set_pde/winding_interior.cpp
  src/level_set_pde/digital_topology.cpp
  src/level_set_pde/closing_interior.cpp
  src/level_set_pde/punched_walls.cpp
  src/level_set_pde/solver.cpp
  src/tv_spline/solver.cpp
  src/tv_spline/hierarchy.cpp
  src/tv_spline/diagnostics.cpp
)
target_link_libraries(pcl_ext_numerics PUBLIC Eigen3::Eigen OpenVDB::openvdb TBB::tbb)
target_include_directories(pcl_ext_numerics PRIVATE ${NANOFLANN_INCLUDE_DIR})

# ---- surface: the PCL glue, templates instantiated once here ----
pcl_ext_add_library(surface
  src/surface/level_set_pde.cpp
  src/surface/tv_spline.cpp
  src/surface/pcl_mesh.cpp
  src/surface/boolean.cpp
  src/surface/vertex_attributes.cpp
  src/surface/mesh_trimming.cpp
  src/surface/height_field.cpp
  src/surface/input_preparation.cpp
  src/surface/normal_orientation.cpp
  src/surface/mls_smoothing.cpp
  src/surface/oriented_mls.cpp
)
target_include_directories(pcl_ext_surface SYSTEM PUBLIC $<BUILD_INTERFACE:${PCL_INCLUDE_DIRS}>)
# PCL's NormalEstimationOMP and MovingLeastSquares are compiled here from PCL's own template
# implementations (normal_orientation.cpp, mls_smoothing.cpp) instead of being loaded from
# libpcl_features and libpcl_surface: those two libraries (and what they load: filters,
# sample_consensus, VTK, qhull) put about 32 MB of resident pages into every process before any
# work (doc/ARCHITECTURE.md, "Memory").
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(pcl_ext_surface PUBLIC pcl_ext_numerics pcl_common pcl_search pcl_kdtree
                                      PRIVATE OpenMP::OpenMP_CXX)

# ---- io: clouds and meshes from and to files by extension, atomic writes (PCL io) ----
pcl_ext_add_library(io
  src/io/cloud_io.cpp
  src/io/mesh_io.cpp
  src/io/format_checks.cpp
  src/io/point_readers.cpp
)
target_include_directories(pcl_ext_io SYSTEM PUBLIC $<BUILD_INTERFACE:${PCL_INCLUDE_DIRS}>)
target_link_libraries(pcl_ext_io PUBLIC pcl_ext_numerics pcl_common pcl_io)

if(PCL_EXT_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(PCL_EXT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(PCL_EXT_FUZZ)
  add_subdirectory(test/fuzz)
endif()
if(PCL_EXT_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# ---- install / export: find_package(pcl_ext) gives pcl_ext::surface, pcl_ext::io, pcl_ext::numerics ----
include(CMakePackageConfigHelpers)
install(TARGETS pcl_ext_numerics pcl_ext_surface pcl_ext_io EXPORT pcl_extTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/pcl_ext DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pcl_extTargets NAMESPACE pcl_ext::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_ext)
set(PCL_EXT_OPENVDB_MODULE_DIR_FOR_CONFIG "${PCL_EXT_OPENVDB_MODULE_DIR}")
configure_package_config_file(cmake/pcl_extConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pcl_extConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_ext)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pcl_extConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_extConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pcl_extConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_ext)
