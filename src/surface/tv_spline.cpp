// SPDX-License-Identifier: BSD-3-Clause
// Explicit instantiations: user code includes the header and links these.
#define PCL_EXT_NO_PRECOMPILE
#include <pcl_ext/surface/tv_spline.h>

template class pcl::TVSpline<pcl::PointNormal>;
template class pcl::TVSpline<pcl::PointXYZRGBNormal>;
