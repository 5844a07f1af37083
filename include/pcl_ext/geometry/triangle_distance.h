// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file triangle_distance.h
  * \brief Exact closest points on triangle meshes: a bounding-volume hierarchy over the triangles
  * with branch and bound on box distances, so no candidate is ever missed (the benchmark's
  * metrics, the viewer's distance colours and any user who needs mesh distances). PCL-free.
  */

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Closest point to \a p on the closed triangle (a, b, c); exact up to rounding, also for
  * degenerate triangles (then the closest point on the three edges). */
Eigen::Vector3d closestPointOnTriangle (const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                        const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/** \brief Exact nearest-triangle queries on a fixed mesh.
  *
  * Triangles of zero area (index repeats or collinear corners) are left out: they have no area
  * and no normal, and in a mesh they lie on the edges of their neighbours.
  */
class TriangleDistance
{
public:
  struct Hit
  {
    double distance = 0.0;     ///< Euclidean distance, mesh units
    int triangle = -1;         ///< index into the mesh's triangles (-1: empty mesh)
    Eigen::Vector3d point = Eigen::Vector3d::Zero (); ///< closest point
  };

  explicit TriangleDistance (const IndexedMesh& mesh);

  /** \brief Closest point of the mesh to \a q. */
  Hit closest (const Eigen::Vector3d& q) const;
  /** \brief Unit normal of triangle \a t (zero for a degenerate one). */
  const Eigen::Vector3d& normal (int t) const { return normals_[t]; }
  bool empty () const { return nodes_.empty (); }

private:
  struct Node
  {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1; ///< children (inner node)
    int first = 0, count = 0;  ///< range in order_ (leaf when count > 0)
  };

  IndexedMesh mesh_; // own copy: the hierarchy stays valid whatever happens to the caller's mesh
  std::vector<Eigen::Vector3d> normals_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

} // namespace numerics
} // namespace pcl_ext
