// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/mls_smoothing.h>

// PCL's implementation, compiled in this one translation unit (its MLSResult members are not
// inline): the library does not link libpcl_surface.
#include <pcl/search/kdtree.h>
#include <pcl/surface/mls.h>
#include <pcl/surface/impl/mls.hpp>

#include <memory>

namespace pcl_ext {
namespace detail {

void
smoothByMLS (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const pcl::Indices& indices, double radius,
             pcl::PointCloud<pcl::PointNormal>& out, pcl::Indices& corresponding)
{
  auto shared_indices = std::make_shared<pcl::Indices> (indices);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>> (false);
  tree->setInputCloud (cloud, shared_indices);
  pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointNormal> mls;
  mls.setInputCloud (cloud);
  mls.setIndices (shared_indices);
  mls.setSearchMethod (tree);
  mls.setComputeNormals (true);
  mls.setPolynomialOrder (2);
  mls.setSearchRadius (radius);
  out.clear ();
  mls.process (out);
  corresponding.clear ();
  if (const pcl::PointIndicesPtr c = mls.getCorrespondingIndices ())
    corresponding = c->indices;
}

} // namespace detail
} // namespace pcl_ext
