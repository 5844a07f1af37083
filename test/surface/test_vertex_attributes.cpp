// SPDX-License-Identifier: BSD-3-Clause
// Vertex attributes of the output (issue 12): colours and intensity from the nearest samples, and
// the confidence of each vertex (distance to the nearest sample, sample density).
#include "shapes.h"

#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/tv_spline.h>
#include <pcl_ext/surface/vertex_attributes.h>

#include <pcl/common/io.h>
#include <pcl/conversions.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>

namespace t = pcl_ext::test;

namespace {

constexpr int kPoints = 4000;
constexpr std::uint32_t kSeed = 5;
constexpr int kResolution = 64;
constexpr double kRightSideFraction = 0.99; ///< issue 12: vertices with the colour of their hemisphere
constexpr std::uint32_t kRed = 0xdc1e1e, kBlue = 0x1e3cdc;
/** 95 % of the vertices of a sphere sampled at random (4000 points, 1/sqrt(density) = 0.056 = 1.8
  * cells at resolution 64) have a sample within this many cells: for uniform random samples
  * P(d > r) = exp(-pi r^2 density), so the 95 % quantile is sqrt(3 / pi) x 1.8 = 1.75 cells (the
  * largest random gaps reach 3.6). */
constexpr double kSupportedCells = 2.0;
constexpr double kSupportedQuantile = 0.95;
/** The middle of a removed cap (|z| > 0.92: radius ~0.39 = 12 cells) is this far from any sample. */
constexpr double kHoleCells = 5.0;
/** In world units (sample_distance x getCellSize ()): every sample has |z| <= 0.92, so the pole is
  * sqrt (2 (1 - 0.92)) = 0.40 from the nearest; the surface the flow spans over the hole is at
  * most that far (flatter than the sphere: nearer). */
constexpr double kHoleWorldMin = 0.30, kHoleWorldMax = 0.42;

/// Euclidean distance between two packed colours.
double
colourDistance (std::uint32_t a, std::uint32_t b)
{
  double d = 0.0;
  for (int s = 0; s <= 16; s += 8)
  {
    const double c = static_cast<double> ((a >> s) & 0xffu) - static_cast<double> ((b >> s) & 0xffu);
    d += c * c;
  }
  return std::sqrt (d);
}

pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr
hemisphereColouredSphere ()
{
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZRGBNormal>> ();
  pcl::copyPointCloud (*t::sphere ().sample (kPoints, kSeed), *cloud);
  for (auto& p : *cloud)
  {
    const std::uint32_t c = p.z > 0.f ? kRed : kBlue;
    p.r = static_cast<std::uint8_t> (c >> 16);
    p.g = static_cast<std::uint8_t> (c >> 8);
    p.b = static_cast<std::uint8_t> (c);
    p.a = 255;
  }
  return cloud;
}

bool
hasField (const pcl::PolygonMesh& mesh, const std::string& name)
{
  return pcl::getFieldIndex (mesh.cloud, name) >= 0;
}

/// Share of the vertices whose colour is nearer their hemisphere's than the other's.
template <typename Method> double
rightSideFraction (Method& method)
{
  method.setInputCloud (hemisphereColouredSphere ());
  method.setResolution (kResolution);
  pcl::PolygonMesh mesh;
  method.reconstruct (mesh);
  EXPECT_FALSE (mesh.polygons.empty ()) << method.getLastError ();
  EXPECT_TRUE (hasField (mesh, "rgb"));
  EXPECT_TRUE (hasField (mesh, "normal_x"));
  EXPECT_TRUE (hasField (mesh, pcl_ext::kSampleDistanceField));
  EXPECT_TRUE (hasField (mesh, pcl_ext::kSampleDensityField));
  pcl::PointCloud<pcl::PointXYZRGBNormal> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  std::size_t right = 0;
  for (const auto& p : v)
  {
    const std::uint32_t c = p.rgba & 0x00ffffffu;
    const std::uint32_t own = p.z > 0.f ? kRed : kBlue, other = p.z > 0.f ? kBlue : kRed;
    right += colourDistance (c, own) < colourDistance (c, other);
  }
  std::cout << right << " of " << v.size () << " vertices have the colour of their side\n";
  return v.empty () ? 0.0 : static_cast<double> (right) / v.size ();
}

/// The vertices' sample_distance (cells) and their z.
void
confidence (const pcl::PolygonMesh& mesh, std::vector<float>& distance, std::vector<float>& z,
            std::vector<float>& density)
{
  const int fd = pcl::getFieldIndex (mesh.cloud, pcl_ext::kSampleDistanceField);
  const int fs = pcl::getFieldIndex (mesh.cloud, pcl_ext::kSampleDensityField);
  ASSERT_GE (fd, 0);
  ASSERT_GE (fs, 0);
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  distance.resize (v.size ());
  density.resize (v.size ());
  z.resize (v.size ());
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    const std::uint8_t* rec = mesh.cloud.data.data () + i * mesh.cloud.point_step;
    std::memcpy (&distance[i], rec + mesh.cloud.fields[fd].offset, 4);
    std::memcpy (&density[i], rec + mesh.cloud.fields[fs].offset, 4);
    z[i] = v[i].z;
  }
}

} // namespace

TEST (VertexAttributes, LevelSetPDEColoursEachHemisphereItsOwn)
{
  pcl::LevelSetPDE<pcl::PointXYZRGBNormal> lsp;
  EXPECT_GE (rightSideFraction (lsp), kRightSideFraction);
}

TEST (VertexAttributes, TVSplineColoursEachHemisphereItsOwn)
{
  pcl::TVSpline<pcl::PointXYZRGBNormal> tvs;
  EXPECT_GE (rightSideFraction (tvs), kRightSideFraction);
}

TEST (VertexAttributes, ConfidenceIsLowOverHolesAndHighOnTheData)
{
  // Caps |z| > 0.92 removed: the patches over them are far from every sample, the rest is not.
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  EXPECT_EQ (lsp.getCellSize (), 0.0) << "no cell before a run";
  lsp.setInputCloud (t::sphereWithoutCaps ().sample (kPoints, kSeed));
  lsp.setResolution (kResolution);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  ASSERT_FALSE (mesh.polygons.empty ()) << lsp.getLastError ();
  const double cell = lsp.getCellSize ();
  EXPECT_FALSE (hasField (mesh, "rgb")) << "no colours in, none out";
  std::vector<float> distance, z, density;
  confidence (mesh, distance, z, density);
  float best_hole = 0.f, density_hole = 1e30f;
  std::vector<float> supported, supported_density;
  for (std::size_t i = 0; i < z.size (); ++i)
  {
    if (std::abs (z[i]) < 0.85f)
    {
      supported.push_back (distance[i]);
      supported_density.push_back (density[i]);
    }
    if (std::abs (z[i]) > 0.99f)
    {
      best_hole = std::max (best_hole, distance[i]);
      density_hole = std::min (density_hole, density[i]);
    }
  }
  ASSERT_FALSE (supported.empty ());
  const auto q = supported.begin () + static_cast<std::ptrdiff_t> (kSupportedQuantile * (supported.size () - 1));
  std::nth_element (supported.begin (), q, supported.end ());
  EXPECT_LT (*q, kSupportedCells);
  EXPECT_GT (best_hole, kHoleCells);
  EXPECT_GE (best_hole * cell, kHoleWorldMin) << "sample_distance is in cells of getCellSize ()";
  EXPECT_LE (best_hole * cell, kHoleWorldMax) << "sample_distance is in cells of getCellSize ()";
  const auto median = supported_density.begin () + static_cast<std::ptrdiff_t> (supported_density.size () / 2);
  std::nth_element (supported_density.begin (), median, supported_density.end ());
  EXPECT_LT (density_hole, 0.5 * *median) << "fewer samples around the patch over a hole";

  pcl::LevelSetPDE<pcl::PointNormal> plain;
  plain.setVertexAttributes (false);
  plain.setInputCloud (t::sphere ().sample (kPoints, kSeed));
  plain.setResolution (32);
  plain.reconstruct (mesh);
  ASSERT_FALSE (mesh.polygons.empty ());
  EXPECT_FALSE (hasField (mesh, pcl_ext::kSampleDistanceField));
  EXPECT_TRUE (hasField (mesh, "normal_x"));

  // A failed run (all points on one spot) leaves no cell behind.
  const auto spot = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  spot->resize (100, (*t::sphere ().sample (1, kSeed))[0]);
  lsp.setInputCloud (spot);
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_EQ (lsp.getCellSize (), 0.0) << "a failed run keeps the cell of the one before";
}

TEST (VertexAttributes, IntensityIsInterpolatedAndFieldsAreReplacedNotRepeated)
{
  // Samples on a plane grid with intensity = x; a mesh of two triangles over it.
  pcl_ext::AttributeSamples s;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j)
    {
      s.points.emplace_back (0.05 * i, 0.05 * j, 0.0);
      s.intensity.push_back (static_cast<float> (0.05 * i));
    }
  pcl::PolygonMesh mesh;
  pcl::PointCloud<pcl::PointXYZ> v;
  for (const auto& p : {Eigen::Vector3f (0.1f, 0.1f, 0.f), Eigen::Vector3f (0.9f, 0.1f, 0.f),
                        Eigen::Vector3f (0.5f, 0.9f, 0.f), Eigen::Vector3f (0.52f, 0.5f, 0.01f)})
    v.push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  mesh.polygons.resize (1);
  mesh.polygons[0].vertices = {0, 1, 2};
  pcl_ext::VertexAttributeOptions opt;
  opt.cell = 0.05;
  ASSERT_TRUE (pcl_ext::addVertexAttributes (s, opt, mesh).ok);
  ASSERT_TRUE (pcl_ext::addVertexAttributes (s, opt, mesh).ok) << "a second call replaces the fields";
  EXPECT_EQ (mesh.cloud.fields.size (), 6u) << "x y z intensity sample_distance sample_density";
  const int fi = pcl::getFieldIndex (mesh.cloud, "intensity");
  const int fd = pcl::getFieldIndex (mesh.cloud, pcl_ext::kSampleDistanceField);
  ASSERT_GE (fi, 0);
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    float value, d;
    std::memcpy (&value, mesh.cloud.data.data () + i * mesh.cloud.point_step + mesh.cloud.fields[fi].offset, 4);
    std::memcpy (&d, mesh.cloud.data.data () + i * mesh.cloud.point_step + mesh.cloud.fields[fd].offset, 4);
    EXPECT_NEAR (value, v[i].x, 0.02) << "vertex " << i;
    EXPECT_LE (d, 0.71f) << "within half a grid diagonal (in cells)";
  }
  // Bad input is refused, the mesh untouched.
  pcl_ext::AttributeSamples bad = s;
  bad.intensity.pop_back ();
  const auto before = mesh.cloud.data;
  EXPECT_FALSE (pcl_ext::addVertexAttributes (bad, opt, mesh).ok);
  EXPECT_FALSE (pcl_ext::addVertexAttributes (pcl_ext::AttributeSamples (), opt, mesh).ok);
  opt.k = 0;
  EXPECT_FALSE (pcl_ext::addVertexAttributes (s, opt, mesh).ok);
  EXPECT_EQ (mesh.cloud.data, before);
}

TEST (VertexAttributes, AppendedSamplesKeepColoursOnlyWhenBothHaveThem)
{
  pcl_ext::AttributeSamples coloured, plain, both;
  coloured.points = {Eigen::Vector3d (0, 0, 0), Eigen::Vector3d (1, 0, 0)};
  coloured.rgb = {kRed, kBlue};
  coloured.intensity = {1.f, 2.f};
  plain.points = {Eigen::Vector3d (0, 1, 0)};
  plain.intensity = {3.f};

  pcl_ext::appendSamples (coloured, both);
  EXPECT_EQ (both.points.size (), 2u) << "an empty target takes the source";
  EXPECT_EQ (both.rgb, coloured.rgb);
  pcl_ext::appendSamples (pcl_ext::AttributeSamples (), both);
  EXPECT_EQ (both.rgb.size (), 2u) << "nothing appended, nothing lost";
  pcl_ext::appendSamples (coloured, both);
  EXPECT_EQ (both.rgb.size (), 4u);
  pcl_ext::appendSamples (plain, both);
  EXPECT_EQ (both.points.size (), 5u);
  EXPECT_TRUE (both.rgb.empty ()) << "a part without colours: none";
  EXPECT_EQ (both.intensity, (std::vector<float>{1.f, 2.f, 1.f, 2.f, 3.f}));
  // The result is consistent: addVertexAttributes takes it.
  pcl::PolygonMesh mesh;
  pcl::PointCloud<pcl::PointXYZ> v;
  v.push_back (pcl::PointXYZ (0.f, 0.f, 0.f));
  v.push_back (pcl::PointXYZ (1.f, 0.f, 0.f));
  v.push_back (pcl::PointXYZ (0.f, 1.f, 0.f));
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  mesh.polygons.resize (1);
  mesh.polygons[0].vertices = {0, 1, 2};
  EXPECT_TRUE (pcl_ext::addVertexAttributes (both, pcl_ext::VertexAttributeOptions (), mesh).ok);
  EXPECT_LT (pcl::getFieldIndex (mesh.cloud, "rgb"), 0);
  EXPECT_GE (pcl::getFieldIndex (mesh.cloud, "intensity"), 0);
}
