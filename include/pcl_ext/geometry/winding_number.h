// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file winding_number.h
  * \brief Generalised winding number of an oriented point cloud, evaluated with a tree and
  * dipole far-field terms: about 1 inside the sampled surface, 0 outside, 1/2 across holes.
  * \note Barill, Dickson, Schmidt, Levin, Jacobson, "Fast winding numbers for soups and clouds",
  * ACM TOG 37(4), 2018: w(q) = sum_i a_i n_i . (p_i - q) / (4 pi |p_i - q|^3), a first-order
  * (dipole) expansion per tree node where the node is far enough. Written here from the formula.
  */

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace numerics {

class WindingNumber
{
public:
  /** \brief Build the tree.
    * \param[in] points  #P sample positions
    * \param[in] normals #P unit normals, oriented outward (zero entries contribute nothing)
    * \param[in] areas   #P area each sample stands for (see pointAreas)
    * \param[in] beta    a node is expanded when the query is closer than beta times its radius
    *                    (accuracy against time; 2 gives a few percent on w) */
  void build (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
              const std::vector<double>& areas, double beta = 2.0);

  /** \brief w at \a q (thread safe after build). */
  double evaluate (const Eigen::Vector3d& q) const;

  bool empty () const { return nodes_.empty (); }

  /** \brief Area per sample: pi r^2 / k with r the distance to the k-th nearest neighbour (the
    * disc around a sample holding its k neighbours, shared among them). */
  static std::vector<double> pointAreas (const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search,
                                         int k = 8);

private:
  struct Node
  {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero (); ///< area-weighted mean of the samples
    Eigen::Vector3d dipole = Eigen::Vector3d::Zero (); ///< sum of a_i n_i
    double radius = 0.0;                               ///< max |p_i - centre|
    int left = -1, right = -1;                         ///< children (inner node)
    int first = 0, count = 0;                          ///< range in order_ (leaf when count > 0)
  };

  std::vector<Eigen::Vector3d> points_;  ///< in tree order
  std::vector<Eigen::Vector3d> weighted_; ///< a_i n_i in tree order
  std::vector<double> smoothing_;        ///< a_i / pi: squared radius of the sample's disc
  std::vector<int> order_;
  std::vector<Node> nodes_;
  double beta2_ = 4.0;
};

} // namespace numerics
} // namespace pcl_ext
