# SPDX-License-Identifier: BSD-3-Clause
# Benchmark harness (bench/README.md). Included by the top level with add_subdirectory(bench),
# which has already found TBB, OpenVDB, Eigen3 and PCL (common search kdtree features io
# surface) and defined pcl_ext_numerics, pcl_ext_surface, pcl_ext_io and (apps/) pcl_ext_cli, sample_mesh.

set(PCL_EXT_BENCH_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory of the ground-truth meshes (bunny00.off, elephant.off, the corpus); default: the
    shared/data beside the checkout; bench_all -data DIR overrides it at run time")

if(NOT TARGET sample_mesh OR NOT TARGET pcl_ext_cli)
  message(WARNING "bench/: needs sample_mesh and pcl_ext_cli (apps/, PCL_EXT_BUILD_APPS); not built")
  return()
endif()

# ---- the README markers bench_all -readme writes between (the metrics are the library's:
# pcl_ext/geometry/mesh_metrics.h) ----
add_library(pcl_ext_bench_report STATIC readme_markers.cpp)
target_include_directories(pcl_ext_bench_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(pcl_ext_bench_report PRIVATE ${PCL_EXT_WARNINGS})

# ---- bench_run: one reconstruction per process (methods.cpp holds the table of methods) ----
# PCL's own reconstructors (pcl::Poisson, pcl::MarchingCubesHoppe) are a module bench_run opens only
# when one of them runs: libpcl_surface loads VTK and qhull (about 20 MB resident), which the other
# methods' processes must not carry in their measured peak memory.
add_library(pcl_ext_bench_pcl_peers MODULE pcl_peers.cpp)
target_include_directories(pcl_ext_bench_pcl_peers SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(pcl_ext_bench_pcl_peers PRIVATE pcl_common pcl_search pcl_kdtree pcl_surface)
target_compile_options(pcl_ext_bench_pcl_peers PRIVATE ${PCL_EXT_WARNINGS})
add_executable(bench_run bench_run.cpp methods.cpp)
target_include_directories(bench_run SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(bench_run PRIVATE pcl_ext_io pcl_ext_cli pcl_common pcl_io ${CMAKE_DL_LIBS})
target_compile_definitions(bench_run PRIVATE
  PCL_EXT_BENCH_PEERS_MODULE="$<TARGET_FILE:pcl_ext_bench_pcl_peers>"
  PCL_EXT_BENCH_PEERS_MODULE_NAME="$<TARGET_FILE_NAME:pcl_ext_bench_pcl_peers>")
add_dependencies(bench_run pcl_ext_bench_pcl_peers)
if(TARGET pcl_ext_surface)
  target_link_libraries(bench_run PRIVATE pcl_ext_surface)
  target_compile_definitions(bench_run PRIVATE PCL_EXT_BENCH_HAVE_LEVELSET)
else()
  message(WARNING "bench/: pcl_ext_surface missing; bench_run is built without 'levelset'")
endif()
target_compile_options(bench_run PRIVATE ${PCL_EXT_WARNINGS})

# ---- bench_all: inputs -> child processes -> metrics -> markdown table ----
add_executable(bench_all bench_all.cpp)
target_link_libraries(bench_all PRIVATE pcl_ext_bench_report pcl_ext_numerics pcl_ext_io pcl_ext_cli)
target_compile_definitions(bench_all PRIVATE
  PCL_EXT_BENCH_RUN="$<TARGET_FILE:bench_run>"
  PCL_EXT_SAMPLE_MESH="$<TARGET_FILE:sample_mesh>"
  PCL_EXT_BENCH_DATA_DIR="${PCL_EXT_BENCH_DATA_DIR}"
  PCL_EXT_BENCH_RESULTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/results")
target_compile_options(bench_all PRIVATE ${PCL_EXT_WARNINGS})
add_dependencies(bench_all bench_run sample_mesh) # run-time dependencies: building bench_all is enough

# ---- test_readme_markers: bench_all -readme's marker replacement ----
if(PCL_EXT_BUILD_TESTS)
  find_package(GTest)
  if(GTest_FOUND)
    include(GoogleTest)
    add_executable(test_readme_markers test_readme_markers.cpp)
    target_link_libraries(test_readme_markers PRIVATE pcl_ext_bench_report GTest::gtest_main)
    target_compile_options(test_readme_markers PRIVATE ${PCL_EXT_WARNINGS})
    gtest_discover_tests(test_readme_markers TEST_PREFIX "bench." DISCOVERY_MODE PRE_TEST)
  endif()
endif()
