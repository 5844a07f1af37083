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

# ---- pcd_to_mesh: the reconstruction CLI ----
add_executable(pcd_to_mesh pcd_to_mesh.cpp)
target_link_libraries(pcd_to_mesh PRIVATE pcl_ext::surface pcl_io)
target_compile_options(pcd_to_mesh PRIVATE ${PCL_EXT_WARNINGS})
# The demo input (no arguments) is found in the source tree, or relative to the executable.
target_compile_definitions(pcd_to_mesh PRIVATE
  PCL_EXT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PCL_EXT_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}/pcl_ext")

# If the pcl_ext libraries are shared, the installed tools find them in <prefix>/lib.
set_target_properties(pcd_to_mesh PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS pcd_to_mesh sample_mesh RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/data/bunny_sample.pcd DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_ext)
