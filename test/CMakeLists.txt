# SPDX-License-Identifier: BSD-3-Clause
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(pcl_ext_test_common STATIC common/shapes.cpp)
target_include_directories(pcl_ext_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(pcl_ext_test_common PUBLIC pcl_ext_surface GTest::gtest GTest::gtest_main)

# One executable per source file under test. Numerics tests must not need PCL.
function(pcl_ext_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

pcl_ext_add_test(test_co_volume pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(test_mesh_topology pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(test_rbf_distance pcl_ext_test_common)
pcl_ext_add_test(test_level_set_pde pcl_ext_test_common)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/exp_scratch.cpp)
  add_executable(exp_scratch exp_scratch.cpp)
  target_link_libraries(exp_scratch PRIVATE pcl_ext_test_common)
endif()
