// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <functional>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Indexed triangle mesh with shared vertices.
  *
  * V  #V 3D vertex positions;  T  #T triangles, each three indices into V, counter-clockwise seen
  * from outside (outward normals) for the meshes this library produces.
  */
struct IndexedMesh
{
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;

  bool empty () const { return triangles.empty (); }
  void clear () { vertices.clear (); triangles.clear (); }
};

/** \brief Similarity map between world coordinates and the normalised unit frame.
  *
  * unit = (world - center) / scale. All numerics run in the unit frame, where the bounding box of
  * the finite input points is centred at the origin and its longest side has length 1.
  */
struct Frame
{
  Eigen::Vector3d center = Eigen::Vector3d::Zero ();
  double scale = 1.0;

  Eigen::Vector3d toUnit (const Eigen::Vector3d& world) const { return (world - center) / scale; }
  Eigen::Vector3d toWorld (const Eigen::Vector3d& unit) const { return unit * scale + center; }

  /** \brief Frame of the bounding box of \a points (longest side -> 1). scale is 1 if degenerate. */
  static Frame fromBoundingBox (const std::vector<Eigen::Vector3d>& points);
};

/** \brief The float32 step at the largest |coordinate| above this fraction of the cloud's extent is
  * reported as lost precision (input and mesh are quantised that coarsely): 1e-4 is a 40th of a
  * cell at resolution 256, where the quantisation starts to show in the mesh's shading; it is
  * reached 840 extents from the origin (a 100 m tile at 84 km, a 1 m object at 840 m). */
constexpr double kPrecisionWarningFraction = 1e-4;

/** \brief The distance between a float32 value of magnitude \a magnitude and the next one up. */
inline double floatStepAt (double magnitude)
{
  const float f = static_cast<float> (magnitude);
  return static_cast<double> (std::nextafter (f, std::numeric_limits<float>::infinity ())) - f;
}

/** \brief Progress report: fraction in [0, 1] and phase name; return false to cancel. */
using ProgressCallback = std::function<bool (double fraction, const std::string& phase)>;

/** \brief Outcome of a numerics routine (the numerics never log; the glue turns this into PCL_ERROR). */
struct Status
{
  bool ok = true;
  std::string message;

  static Status success () { return {}; }
  static Status failure (std::string msg) { return {false, std::move (msg)}; }
};

/** \brief Neighbour queries on the input points, in the unit frame.
  *
  * The PCL glue implements it with the user's pcl::search object, so every neighbour query of the
  * library goes through that object. Implementations must be safe to call from several threads.
  */
class NeighborSearch
{
public:
  virtual ~NeighborSearch () = default;
  /** \brief k nearest input points to \a query (unit frame). Fills \a indices (into the point
    * arrays given to the numerics) nearest first, and \a sq_dist (unit frame, squared). */
  virtual void knn (const Eigen::Vector3d& query, int k, std::vector<int>& indices,
                    std::vector<double>& sq_dist) const = 0;
  /** \brief All input points within \a radius (unit frame) of \a query, in any order. */
  virtual void radius (const Eigen::Vector3d& query, double radius, std::vector<int>& indices,
                       std::vector<double>& sq_dist) const = 0;
};

} // namespace numerics
} // namespace pcl_ext
