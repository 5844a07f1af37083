// SPDX-License-Identifier: BSD-3-Clause
// Shared test fixtures: analytic shapes with a signed distance (negative inside) and area-weighted
// samples with outward normals, built with fixed seeds. Every draw is a raw std::mt19937 value
// (no std::*_distribution, whose output differs between standard libraries), so a seed gives
// the same samples everywhere.
#pragma once

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/core/types.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <functional>
#include <string>

namespace pcl_ext {
namespace test {

struct Shape
{
  std::string name;
  int genus = 0;
  double volume = 0.0;                                    ///< analytic enclosed volume
  std::function<double (const Eigen::Vector3d&)> sdf;     ///< signed distance (exact near the surface)
  /** n samples, area-weighted, outward normals, fixed seed. */
  std::function<pcl::PointCloud<pcl::PointNormal>::Ptr (int n, std::uint32_t seed)> sample;
};

Shape sphere (double radius = 1.0);
Shape torus (double major = 1.0, double minor = 0.4);
Shape twoSpheres ();          ///< two overlapping unit spheres, centres 1.2 apart (genus 0)
Shape genusTwo ();            ///< two tori whose tubes overlap in one region (genus 2)
/** Two spheres of radius 0.5 centred at (+-1, 0, 0) joined by a rod of radius \a rod along x
  * (genus 0; volume not set). */
Shape dumbbell (double rod);
/** Two spheres of radius 0.5 centred at (+-1, 0, 0) joined by two rods along x: one of radius
  * 0.15 through y = 0.2, one of radius \a thin_rod through y = -0.25 (a loop: genus 1; volume not
  * set). A thin rod a voxel or so across is a handle the data shows that a free flow cuts. */
Shape dumbbellLoop (double thin_rod);
/** Unit sphere whose samples with |z| > cut are removed (two holes); sdf/volume of the full sphere. */
Shape sphereWithoutCaps (double cut = 0.92);

/** Axis-aligned box of half extents \a half centred at the origin: sharp creases and corners, exact
  * face normals (genus 0); a small half extent makes a thin plate. */
Shape box (const Eigen::Vector3d& half);

/** A sphere of \a radius at the origin joined by a box of half extents \a fin_half centred there
  * (a thin one: a fin through the sphere, sticking out of it; genus 0, volume not set). */
Shape sphereWithFin (double radius, const Eigen::Vector3d& fin_half);

/** A sphere of \a radius at the origin with a slot \a gap wide cut into it: the slab |z| < gap / 2,
  * 0 < x removed up to the centre (a mouth: a narrow opening between two lips that meet inside;
  * genus 0, volume not set). */
Shape sphereWithSlot (double radius, double gap);

/** A sphere of \a radius at the origin with a closed flat void inside: the box of half extents
  * (radius / 2, radius / 2, thickness / 2) at its centre removed (two closed surfaces, the void's
  * facing into it; genus 0 each, volume set). */
Shape sphereWithVoid (double radius, double thickness);

/** A cup: the box of half extents (0.6, 0.6, 0.6) with the box of half extents (0.3, 0.3, 0.6)
  * removed from the top down to \a floor above the outer box's bottom (a well with a floor
  * \a floor thick under thick walls; genus 0, volume 1.728 - 0.36 (1.2 - floor)). */
Shape cup (double floor);

/** The cloud moved by \a offset (normals kept). */
pcl::PointCloud<pcl::PointNormal>::Ptr translated (const pcl::PointCloud<pcl::PointNormal>& cloud,
                                                   const Eigen::Vector3d& offset);
/** Volume of the lens where two balls of radius \a r with centres \a d apart overlap (0 <= d <= 2r). */
double lensVolume (double r, double d);

/** Copy xyz only. */
pcl::PointCloud<pcl::PointXYZ>::Ptr dropNormals (const pcl::PointCloud<pcl::PointNormal>& cloud);
/** Flip the normal of every other point (unoriented input). */
pcl::PointCloud<pcl::PointNormal>::Ptr scrambleOrientation (const pcl::PointCloud<pcl::PointNormal>& cloud);
/** Gaussian noise of \a sigma along random directions (fixed seed). */
pcl::PointCloud<pcl::PointNormal>::Ptr addNoise (const pcl::PointCloud<pcl::PointNormal>& cloud, double sigma,
                                                 std::uint32_t seed);

/** \a fraction x size outliers appended, uniform in the bounding box enlarged by 10 % per side,
  * with random unit normals (fixed seed; raw mt19937 draws, no std distribution). */
pcl::PointCloud<pcl::PointNormal>::Ptr addOutliers (const pcl::PointCloud<pcl::PointNormal>& cloud, double fraction,
                                                    std::uint32_t seed);
/** \a count strays appended at \a distance bounding-box diagonals from the box centre, in random
  * directions, with random unit normals (a scan's stray returns). */
pcl::PointCloud<pcl::PointNormal>::Ptr addStrays (const pcl::PointCloud<pcl::PointNormal>& cloud, int count,
                                                  double distance, std::uint32_t seed);

/** Distances of mesh vertices and of area samples to the analytic surface |sdf|. */
struct SurfaceError
{
  double mean = 0.0;
  double max = 0.0;
};
SurfaceError surfaceError (const numerics::IndexedMesh& mesh, const Shape& shape);

/** Longest side of the cloud's bounding box over \a resolution: the finest voxel (LevelSetPDE) or
  * spline cell (TVSpline) in world units. */
template <typename CloudT> double
cellSize (const CloudT& cloud, int resolution)
{
  Eigen::Vector3f lo = cloud[0].getVector3fMap (), hi = lo;
  for (const auto& p : cloud)
  {
    lo = lo.cwiseMin (p.getVector3fMap ());
    hi = hi.cwiseMax (p.getVector3fMap ());
  }
  return (hi - lo).maxCoeff () / resolution;
}

/** GoogleTest expectations: closed, manifold, consistently and outward oriented, one component,
  * Euler characteristic 2 - 2 genus. */
void expectClosedManifold (const numerics::MeshTopology& topo, int genus);

} // namespace test
} // namespace pcl_ext
