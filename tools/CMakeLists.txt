# SPDX-License-Identifier: BSD-3-Clause
# Command-line tools. Included from the top level with add_subdirectory(tools), which has already
# found PCL (with io), Eigen and OpenVDB and defined pcl_ext::surface.

# ---- pcl_ext_sampling: OFF reader + reproducible mesh sampling (also linked by bench/) ----
add_library(pcl_ext_sampling STATIC mesh_sampling.cpp)
target_include_directories(pcl_ext_sampling PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcl_ext_sampling PUBLIC pcl_common pcl_io Eigen3::Eigen)
target_compile_options(pcl_ext_sampling PRIVATE ${PCL_EXT_WARNINGS})

add_executable(sample_mesh sample_mesh.cpp)
target_link_libraries(sample_mesh PRIVATE pcl_ext_sampling)
target_compile_options(sample_mesh PRIVATE ${PCL_EXT_WARNINGS})

install(TARGETS sample_mesh RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
