# SPDX-License-Identifier: BSD-3-Clause
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(pcl_ext_test_common STATIC common/shapes.cpp)
target_include_directories(pcl_ext_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(pcl_ext_test_common PUBLIC pcl_ext_surface GTest::gtest GTest::gtest_main)
target_compile_options(pcl_ext_test_common PRIVATE ${PCL_EXT_WARNINGS})

# Per-test time limit: the sanitizer build runs the heaviest tests 3-5 times slower.
if(PCL_EXT_SANITIZE)
  set(PCL_EXT_TEST_TIMEOUT 1500)
else()
  set(PCL_EXT_TEST_TIMEOUT 300)
endif()

# One executable per source file under test. Numerics tests must not need PCL.
# Sources mirror include/pcl_ext/: test/<room>/test_<piece>.cpp.
function(pcl_ext_add_test room name)
  add_executable(${name} ${room}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE ${PCL_EXT_WARNINGS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${PCL_EXT_TEST_TIMEOUT})
endfunction()

pcl_ext_add_test(level_set_pde test_co_volume pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(level_set_pde test_digital_topology pcl_ext_numerics GTest::gtest_main)
target_include_directories(test_digital_topology PRIVATE ${PROJECT_SOURCE_DIR}/src) # a private header
pcl_ext_add_test(geometry test_mesh_topology pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(geometry test_mesh_metrics pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(geometry test_point_index pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(solvers test_pcg pcl_ext_numerics GTest::gtest_main)
pcl_ext_add_test(level_set_pde test_rbf_distance pcl_ext_test_common)
pcl_ext_add_test(geometry test_resolution_choice pcl_ext_test_common)
pcl_ext_add_test(surface test_level_set_pde pcl_ext_test_common)
pcl_ext_add_test(surface test_tv_spline pcl_ext_test_common)
pcl_ext_add_test(surface test_automatic_resolution pcl_ext_test_common)
pcl_ext_add_test(surface test_normal_orientation pcl_ext_test_common)
pcl_ext_add_test(surface test_robustness pcl_ext_test_common)
pcl_ext_add_test(surface test_custom_point pcl_ext_test_common)
pcl_ext_add_test(surface test_boolean pcl_ext_test_common)
pcl_ext_add_test(surface test_vertex_attributes pcl_ext_test_common)
pcl_ext_add_test(surface test_mesh_trimming pcl_ext_test_common)
pcl_ext_add_test(grid test_handle_carving pcl_ext_test_common)
if(TARGET pcl_ext_io)
  pcl_ext_add_test(io test_cloud_io pcl_ext_io GTest::gtest_main)
  pcl_ext_add_test(io test_mesh_io pcl_ext_io GTest::gtest_main)
endif()

# Command-line tool and installed-package tests (shell drivers).
if(TARGET pcd_to_mesh AND TARGET sample_mesh)
  foreach(case help automatic_resolution bad_flag bad_value empty_input missing_input unknown_extension output_faults normals_faults
               valid_sphere valid_bunny output_formats normals_input sample_mesh
               tvspline_sphere tvspline_no_normals tvspline_bad_flag far_from_origin boolean colours trim height_field)
    add_test(NAME cli.${case}
             COMMAND ${PROJECT_SOURCE_DIR}/test/cli/cli_tests.sh ${case}
                     $<TARGET_FILE:pcd_to_mesh> $<TARGET_FILE:sample_mesh> ${PROJECT_SOURCE_DIR}/data)
    set_tests_properties(cli.${case} PROPERTIES TIMEOUT ${PCL_EXT_TEST_TIMEOUT})
  endforeach()
  # Hostile files, lying headers, bad arguments, signals, full disk, concurrent writers: one row each.
  add_test(NAME faults.sweep
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/fault_sweep.sh $<TARGET_FILE:pcd_to_mesh> $<TARGET_FILE:sample_mesh>)
  # COST: started first under ctest -j2 on a clean tree (no timing history; ctest otherwise runs
  # in declaration order and the longest test, last, ran alone: 765 s under ASan).
  set_tests_properties(faults.sweep PROPERTIES TIMEOUT 1800 COST 1000)
endif()
# Viewer tests: pcd_to_mesh -screenshot / -view and mesh_viewer, rendered under xvfb-run.
if(TARGET pcd_to_mesh AND TARGET mesh_viewer AND TARGET png_stats)
  foreach(case screenshot mesh_viewer view_errors screenshot_repeat interactive)
    add_test(NAME view.${case}
             COMMAND ${PROJECT_SOURCE_DIR}/test/cli/view_tests.sh ${case}
                     $<TARGET_FILE:pcd_to_mesh> $<TARGET_FILE:mesh_viewer> $<TARGET_FILE:png_stats>)
    # One at a time: concurrent "xvfb-run -a" can pick the same display number, and the server
    # of one test then dies under another (seen once: a screenshot aborted with -j2).
    set_tests_properties(view.${case} PROPERTIES TIMEOUT 300 RESOURCE_LOCK xvfb)
  endforeach()
endif()
add_test(NAME consumer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(consumer PROPERTIES TIMEOUT 900)
# The build without the viewer (PCL_EXT_WITH_VIEWER=OFF) in a temporary tree: pcd_to_mesh only.
# (Not the sanitizer stage's own viewer-less build: its tools keep every library PCL's link line
# names, X11 and VTK rendering among them, so the check would not hold there.)
add_test(NAME headless COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/headless/run_headless_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(headless PROPERTIES TIMEOUT 1500 COST 900)
