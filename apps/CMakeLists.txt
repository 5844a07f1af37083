# SPDX-License-Identifier: BSD-3-Clause
# Command-line tools. Included from the top level with add_subdirectory(apps), which has already
# found PCL (with io), Eigen and OpenVDB and defined pcl_ext::surface.

# ---- pcl_ext_cli: the strict argument parser of the tools and the benchmark (header only) ----
add_library(pcl_ext_cli INTERFACE)
target_include_directories(pcl_ext_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(sample_mesh sample_mesh.cpp)
target_link_libraries(sample_mesh PRIVATE pcl_ext_io pcl_ext_cli)
target_compile_options(sample_mesh PRIVATE ${PCL_EXT_WARNINGS})

# ---- pcl_ext_view: viewer and offscreen PNG screenshots (PCLVisualizer, VTK 9, X11) ----
# Only mesh_view.cpp includes the visualization headers. Rendering needs an X display (Debian's
# VTK renders through GLX); the tests run under xvfb-run. PCL_EXT_WITH_VIEWER=OFF builds the same
# interface without rendering (view_headless.cpp): pcd_to_mesh then needs no VTK rendering and no
# X, refuses -view / -screenshot with one line, and mesh_viewer / png_stats are not built.
if(PCL_EXT_WITH_VIEWER)
  find_package(PCL 1.13 REQUIRED COMPONENTS visualization)
  find_package(X11 REQUIRED)
  set(PCL_EXT_VTK_MODULES VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore VTK::IOImage
      VTK::RenderingCore VTK::RenderingAnnotation VTK::RenderingOpenGL2 VTK::RenderingFreeType
      VTK::InteractionStyle)
  add_library(pcl_ext_view STATIC mesh_view.cpp x_display.cpp view_common.cpp)
  target_link_libraries(pcl_ext_view PRIVATE pcl_visualization ${PCL_EXT_VTK_MODULES} X11::X11)
  vtk_module_autoinit(TARGETS pcl_ext_view MODULES ${PCL_EXT_VTK_MODULES})
  # The same viewer as a module for pcd_to_mesh, opened only for -view / -screenshot
  # (view_loader.cpp): a run that does not draw does not load the rendering stack (about 12 MB).
  add_library(pcl_ext_view_module MODULE view_module.cpp mesh_view.cpp x_display.cpp view_common.cpp)
  target_link_libraries(pcl_ext_view_module PRIVATE pcl_visualization ${PCL_EXT_VTK_MODULES} X11::X11
                        pcl_common pcl_io pcl_ext_io pcl_kdtree)
  vtk_module_autoinit(TARGETS pcl_ext_view_module MODULES ${PCL_EXT_VTK_MODULES})
  target_include_directories(pcl_ext_view_module SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_options(pcl_ext_view_module PRIVATE ${PCL_EXT_WARNINGS})
  install(TARGETS pcl_ext_view_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/pcl_ext)
  add_library(pcl_ext_view_lazy STATIC view_loader.cpp view_common.cpp)
  target_compile_definitions(pcl_ext_view_lazy PRIVATE
    PCL_EXT_VIEW_MODULE_NAME="$<TARGET_FILE_NAME:pcl_ext_view_module>"
    PCL_EXT_VIEW_MODULE_INSTALLED="../${CMAKE_INSTALL_LIBDIR}/pcl_ext/$<TARGET_FILE_NAME:pcl_ext_view_module>"
    PCL_EXT_VIEW_MODULE_BUILT="$<TARGET_FILE:pcl_ext_view_module>")
  target_link_libraries(pcl_ext_view_lazy PRIVATE ${CMAKE_DL_LIBS})
  add_dependencies(pcl_ext_view_lazy pcl_ext_view_module)
  set(PCL_EXT_CLI_VIEW pcl_ext_view_lazy)
else()
  add_library(pcl_ext_view STATIC view_headless.cpp view_common.cpp)
  set(PCL_EXT_CLI_VIEW pcl_ext_view)
endif()
set(PCL_EXT_VIEW_LIBS pcl_ext_view ${PCL_EXT_CLI_VIEW})
list(REMOVE_DUPLICATES PCL_EXT_VIEW_LIBS)
foreach(view_lib ${PCL_EXT_VIEW_LIBS})
  target_include_directories(${view_lib} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(${view_lib} SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
  target_link_libraries(${view_lib} PUBLIC pcl_common pcl_io PRIVATE pcl_ext_io pcl_kdtree)
  target_compile_options(${view_lib} PRIVATE ${PCL_EXT_WARNINGS})
endforeach()

if(PCL_EXT_WITH_VIEWER)
  add_executable(mesh_viewer mesh_viewer.cpp)
  target_link_libraries(mesh_viewer PRIVATE pcl_ext_view pcl_ext_io pcl_ext_cli)
  target_compile_options(mesh_viewer PRIVATE ${PCL_EXT_WARNINGS})
  set_target_properties(mesh_viewer PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS mesh_viewer RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

  # png_stats: size and coverage of a PNG, for the screenshot tests (not installed).
  add_executable(png_stats png_stats.cpp)
  target_link_libraries(png_stats PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOImage)
  target_compile_options(png_stats PRIVATE ${PCL_EXT_WARNINGS})
endif()

# ---- pcd_to_mesh: the reconstruction CLI ----
add_executable(pcd_to_mesh pcd_to_mesh.cpp)
target_link_libraries(pcd_to_mesh PRIVATE pcl_ext::surface pcl_ext_io pcl_ext_cli ${PCL_EXT_CLI_VIEW})
target_compile_options(pcd_to_mesh PRIVATE ${PCL_EXT_WARNINGS})
# The demo input (no arguments) is found in the source tree, or relative to the executable.
target_compile_definitions(pcd_to_mesh PRIVATE
  PCL_EXT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PCL_EXT_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}/pcl_ext")

# If the pcl_ext libraries are shared, the installed tools find them in <prefix>/lib.
set_target_properties(pcd_to_mesh PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS pcd_to_mesh sample_mesh RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/data/bunny_sample.pcd DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_ext)
