# SPDX-License-Identifier: BSD-3-Clause
# Benchmark harness (bench/README.md). Included by the top level with add_subdirectory(bench),
# which has already found TBB, OpenVDB, Eigen3 and PCL (common search kdtree features io
# surface) and defined pcl_ext_numerics, pcl_ext_surface and (tools/) pcl_ext_sampling, sample_mesh.

set(PCL_EXT_BENCH_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory of the ground-truth meshes (bunny00.off, elephant.off, the corpus); default: the
    shared/data beside the checkout; bench_all -data DIR overrides it at run time")

if(NOT TARGET pcl_ext_sampling OR NOT TARGET pcl_ext_numerics)
  message(WARNING "bench/: needs pcl_ext_sampling (tools/) and pcl_ext_numerics; not built")
  return()
endif()

# OpenMP only parallelises the metric queries (optional: without it they run serially).
find_package(OpenMP COMPONENTS CXX QUIET)

# ---- metrics: exact mesh-to-mesh distances, F-score, normals, topology (doc/QUALITY.md) ----
add_library(pcl_ext_bench_metrics STATIC mesh_metrics.cpp)
target_include_directories(pcl_ext_bench_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(pcl_ext_bench_metrics SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(pcl_ext_bench_metrics
  PUBLIC pcl_ext_numerics pcl_ext_sampling pcl_common pcl_io Eigen3::Eigen)
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(pcl_ext_bench_metrics PUBLIC OpenMP::OpenMP_CXX)
endif()
target_compile_options(pcl_ext_bench_metrics PRIVATE ${PCL_EXT_WARNINGS})

# ---- bench_run: one reconstruction per process (methods.cpp holds the table of methods) ----
add_executable(bench_run bench_run.cpp methods.cpp)
target_include_directories(bench_run SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(bench_run PRIVATE pcl_common pcl_io pcl_search pcl_kdtree pcl_surface)
if(TARGET pcl_ext_surface)
  target_link_libraries(bench_run PRIVATE pcl_ext_surface)
  target_compile_definitions(bench_run PRIVATE PCL_EXT_BENCH_HAVE_LEVELSET)
else()
  message(WARNING "bench/: pcl_ext_surface missing; bench_run is built without 'levelset'")
endif()
target_compile_options(bench_run PRIVATE ${PCL_EXT_WARNINGS})

# ---- bench_all: inputs -> child processes -> metrics -> markdown table ----
add_executable(bench_all bench_all.cpp)
target_link_libraries(bench_all PRIVATE pcl_ext_bench_metrics)
target_compile_definitions(bench_all PRIVATE
  PCL_EXT_BENCH_RUN="$<TARGET_FILE:bench_run>"
  PCL_EXT_SAMPLE_MESH="$<TARGET_FILE:sample_mesh>"
  PCL_EXT_BENCH_DATA_DIR="${PCL_EXT_BENCH_DATA_DIR}"
  PCL_EXT_BENCH_RESULTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/results")
target_compile_options(bench_all PRIVATE ${PCL_EXT_WARNINGS})
add_dependencies(bench_all bench_run sample_mesh) # run-time dependencies: building bench_all is enough

# ---- test_metrics: the metric code on analytic shapes (no data files, seconds) ----
if(PCL_EXT_BUILD_TESTS)
  find_package(GTest)
  if(GTest_FOUND)
    include(GoogleTest)
    add_executable(test_metrics test_metrics.cpp)
    target_link_libraries(test_metrics PRIVATE pcl_ext_bench_metrics GTest::gtest_main)
    target_compile_options(test_metrics PRIVATE ${PCL_EXT_WARNINGS})
    gtest_discover_tests(test_metrics TEST_PREFIX "bench." DISCOVERY_MODE PRE_TEST)
  endif()
endif()
