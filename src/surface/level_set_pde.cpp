// SPDX-License-Identifier: BSD-3-Clause
// Explicit instantiations: user code includes the header and links these.
#define PCL_EXT_NO_PRECOMPILE
#include <pcl_ext/surface/level_set_pde.h>

template class pcl::LevelSetPDE<pcl::PointXYZ>;
template class pcl::LevelSetPDE<pcl::PointNormal>;
template class pcl::LevelSetPDE<pcl::PointXYZRGBNormal>;
