// SPDX-License-Identifier: BSD-3-Clause
#include "shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace pcl_ext {
namespace test {

namespace {

constexpr double kPi = 3.14159265358979323846;

pcl::PointNormal
makePoint (const Eigen::Vector3d& p, const Eigen::Vector3d& n)
{
  pcl::PointNormal q;
  q.getVector3fMap () = p.cast<float> ();
  q.getNormalVector3fMap () = n.normalized ().cast<float> ();
  q.curvature = 0.f;
  return q;
}

/// Uniform in (0, 1) from one raw 32-bit draw (the same on every standard library).
double
rawUniform (std::mt19937& rng)
{
  return (static_cast<double> (rng ()) + 0.5) / 4294967296.0;
}

Eigen::Vector3d
rawDirection (std::mt19937& rng)
{
  const double z = 2.0 * rawUniform (rng) - 1.0;
  const double phi = 2.0 * kPi * rawUniform (rng);
  const double r = std::sqrt (std::max (0.0, 1.0 - z * z));
  return {r * std::cos (phi), r * std::sin (phi), z};
}

/// Standard normal from two raw draws (Box-Muller), the same on every standard library.
double
rawNormal (std::mt19937& rng)
{
  const double u1 = rawUniform (rng), u2 = rawUniform (rng);
  return std::sqrt (-2.0 * std::log (u1)) * std::cos (2.0 * kPi * u2);
}

/// Uniform integer in [0, n) from one raw draw (n small: the bias is below 1e-9).
int
rawIndex (std::mt19937& rng, int n)
{
  return std::min (n - 1, static_cast<int> (rawUniform (rng) * n));
}


double
torusSdf (const Eigen::Vector3d& x, const Eigen::Vector3d& c, double R, double r)
{
  const Eigen::Vector3d p = x - c;
  const double q = std::hypot (p.x (), p.y ()) - R;
  return std::hypot (q, p.z ()) - r;
}

/// Area-weighted torus sample (axis z): theta around the tube by rejection on (R + r cos theta).
void
sampleTorus (std::mt19937& rng, const Eigen::Vector3d& c, double R, double r, Eigen::Vector3d& p, Eigen::Vector3d& n)
{
  const auto u = [] (std::mt19937& g) { return rawUniform (g); };
  double theta;
  do
    theta = 2.0 * kPi * u (rng);
  while (u (rng) * (R + r) > R + r * std::cos (theta));
  const double phi = 2.0 * kPi * u (rng);
  n = Eigen::Vector3d (std::cos (theta) * std::cos (phi), std::cos (theta) * std::sin (phi), std::sin (theta));
  p = c + Eigen::Vector3d (R * std::cos (phi), R * std::sin (phi), 0.0) + r * n;
}

} // namespace

Shape
sphere (double radius)
{
  Shape s;
  s.name = "sphere";
  s.volume = 4.0 / 3.0 * kPi * radius * radius * radius;
  s.sdf = [radius] (const Eigen::Vector3d& x) { return x.norm () - radius; };
  s.sample = [radius] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    for (int i = 0; i < n; ++i)
    {
      const Eigen::Vector3d d = rawDirection (rng);
      cloud->push_back (makePoint (radius * d, d));
    }
    return cloud;
  };
  return s;
}

pcl::PointCloud<pcl::PointNormal>::Ptr
translated (const pcl::PointCloud<pcl::PointNormal>& cloud, const Eigen::Vector3d& offset)
{
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (cloud);
  for (auto& p : *out)
    p.getVector3fMap () = (p.getVector3fMap ().cast<double> () + offset).cast<float> ();
  return out;
}

double
lensVolume (double r, double d)
{
  // Two spherical caps of height r - d/2: pi (4r + d) (2r - d)^2 / 12.
  return kPi * (4.0 * r + d) * (2.0 * r - d) * (2.0 * r - d) / 12.0;
}

Shape
torus (double R, double r)
{
  Shape s;
  s.name = "torus";
  s.genus = 1;
  s.volume = 2.0 * kPi * kPi * R * r * r;
  s.sdf = [R, r] (const Eigen::Vector3d& x) { return torusSdf (x, Eigen::Vector3d::Zero (), R, r); };
  s.sample = [R, r] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    Eigen::Vector3d p, nn;
    for (int i = 0; i < n; ++i)
    {
      sampleTorus (rng, Eigen::Vector3d::Zero (), R, r, p, nn);
      cloud->push_back (makePoint (p, nn));
    }
    return cloud;
  };
  return s;
}

Shape
twoSpheres ()
{
  Shape s;
  s.name = "two_spheres";
  const Eigen::Vector3d a (-0.6, 0, 0), b (0.6, 0, 0);
  // Union of two unit spheres at distance 1.2: 2 * sphere - lens, lens = pi (4 + d)(2 - d)^2 / 12.
  const double d = 1.2;
  s.volume = 2.0 * 4.0 / 3.0 * kPi - kPi * (4.0 + d) * (2.0 - d) * (2.0 - d) / 12.0;
  s.sdf = [a, b] (const Eigen::Vector3d& x) { return std::min ((x - a).norm () - 1.0, (x - b).norm () - 1.0); };
  s.sample = [a, b] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    const auto pick = [] (std::mt19937& g) { return rawIndex (g, 2); };
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    while (static_cast<int> (cloud->size ()) < n)
    {
      const bool first = pick (rng) == 0;
      const Eigen::Vector3d dir = rawDirection (rng);
      const Eigen::Vector3d p = (first ? a : b) + dir;
      if (((first ? b : a) - p).norm () < 1.0)
        continue; // inside the other sphere
      cloud->push_back (makePoint (p, dir));
    }
    return cloud;
  };
  return s;
}

Shape
dumbbell (double rod)
{
  Shape s;
  s.name = "dumbbell";
  const Eigen::Vector3d a (-1.0, 0, 0), b (1.0, 0, 0);
  const double r = 0.5;
  auto rodSdf = [rod] (const Eigen::Vector3d& x) {
    return std::max (std::hypot (x.y (), x.z ()) - rod, std::abs (x.x ()) - 1.0);
  };
  s.sdf = [=] (const Eigen::Vector3d& x) {
    return std::min ({(x - a).norm () - r, (x - b).norm () - r, rodSdf (x)});
  };
  s.sample = [=] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    const auto u = [] (std::mt19937& g) { return rawUniform (g); };
    const double sphere_area = 4.0 * kPi * r * r, rod_area = 2.0 * kPi * rod * 1.0; // rod between the spheres
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    while (static_cast<int> (cloud->size ()) < n)
    {
      const double pick = u (rng) * (2.0 * sphere_area + rod_area);
      Eigen::Vector3d p, nn;
      if (pick < 2.0 * sphere_area)
      {
        nn = rawDirection (rng);
        p = (pick < sphere_area ? a : b) + r * nn;
        if (rodSdf (p) < 0.0)
          continue; // where the rod enters
      }
      else
      {
        const double t = -0.5 + u (rng), phi = 2.0 * kPi * u (rng);
        nn = Eigen::Vector3d (0.0, std::cos (phi), std::sin (phi));
        p = Eigen::Vector3d (t, 0.0, 0.0) + rod * nn;
        if ((p - a).norm () < r || (p - b).norm () < r)
          continue; // inside a sphere
      }
      cloud->push_back (makePoint (p, nn));
    }
    return cloud;
  };
  return s;
}


Shape
dumbbellLoop (double thin_rod)
{
  Shape s;
  s.name = "dumbbell_loop";
  s.genus = 1;
  const Eigen::Vector3d a (-1.0, 0, 0), b (1.0, 0, 0);
  const double r = 0.5;
  // Rods along x from -1 to 1 (their ends inside the balls): centre y, radius.
  const double rod_y[2] = {0.2, -0.25}, rod_r[2] = {0.15, thin_rod};
  auto rodSdf = [=] (int k, const Eigen::Vector3d& x) {
    return std::max (std::hypot (x.y () - rod_y[k], x.z ()) - rod_r[k], std::abs (x.x ()) - 1.0);
  };
  s.sdf = [=] (const Eigen::Vector3d& x) {
    return std::min ({(x - a).norm () - r, (x - b).norm () - r, rodSdf (0, x), rodSdf (1, x)});
  };
  s.sample = [=] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    const double sphere_area = 4.0 * kPi * r * r;
    const double rod_area[2] = {2.0 * kPi * rod_r[0] * 2.0, 2.0 * kPi * rod_r[1] * 2.0};
    const double total = 2.0 * sphere_area + rod_area[0] + rod_area[1];
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    while (static_cast<int> (cloud->size ()) < n)
    {
      const double pick = rawUniform (rng) * total;
      Eigen::Vector3d p, nn;
      int part;
      if (pick < 2.0 * sphere_area)
      {
        part = pick < sphere_area ? 0 : 1;
        nn = rawDirection (rng);
        p = (part == 0 ? a : b) + r * nn;
      }
      else
      {
        const int k = pick < 2.0 * sphere_area + rod_area[0] ? 0 : 1;
        part = 2 + k;
        const double t = -1.0 + 2.0 * rawUniform (rng), phi = 2.0 * kPi * rawUniform (rng);
        nn = Eigen::Vector3d (0.0, std::cos (phi), std::sin (phi));
        p = Eigen::Vector3d (t, rod_y[k], 0.0) + rod_r[k] * nn;
      }
      // Keep only the union's surface: outside every other part.
      const double others[4] = {(p - a).norm () - r, (p - b).norm () - r, rodSdf (0, p), rodSdf (1, p)};
      bool inside = false;
      for (int q = 0; q < 4; ++q)
        inside = inside || (q != part && others[q] < 0.0);
      if (!inside)
        cloud->push_back (makePoint (p, nn));
    }
    return cloud;
  };
  return s;
}

Shape
genusTwo ()
{
  Shape s;
  s.name = "genus_two";
  s.genus = 2;
  const double R = 1.0, r = 0.5, off = 1.3; // tubes overlap once (2R < 2 off < 2(R + r))
  const Eigen::Vector3d a (-off, 0, 0), b (off, 0, 0);
  s.volume = 0.0; // not used: the overlap has no closed form
  s.sdf = [=] (const Eigen::Vector3d& x) { return std::min (torusSdf (x, a, R, r), torusSdf (x, b, R, r)); };
  s.sample = [=] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    const auto pick = [] (std::mt19937& g) { return rawIndex (g, 2); };
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    Eigen::Vector3d p, nn;
    while (static_cast<int> (cloud->size ()) < n)
    {
      const bool first = pick (rng) == 0;
      sampleTorus (rng, first ? a : b, R, r, p, nn);
      if (torusSdf (p, first ? b : a, R, r) < 0.0)
        continue;
      cloud->push_back (makePoint (p, nn));
    }
    return cloud;
  };
  return s;
}

Shape
sphereWithoutCaps (double cut)
{
  Shape s = sphere (1.0);
  s.name = "sphere_without_caps";
  s.sample = [cut] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    while (static_cast<int> (cloud->size ()) < n)
    {
      const Eigen::Vector3d d = rawDirection (rng);
      if (std::abs (d.z ()) > cut)
        continue;
      cloud->push_back (makePoint (d, d));
    }
    return cloud;
  };
  return s;
}

Shape
box (const Eigen::Vector3d& half)
{
  Shape s;
  s.name = "box";
  s.volume = 8.0 * half.prod ();
  s.sdf = [half] (const Eigen::Vector3d& x) {
    const Eigen::Vector3d q = x.cwiseAbs () - half;
    return q.cwiseMax (0.0).norm () + std::min (q.maxCoeff (), 0.0);
  };
  s.sample = [half] (int n, std::uint32_t seed) {
    std::mt19937 rng (seed);
    // Face pairs normal to x, y, z, chosen with probability proportional to their area.
    const Eigen::Vector3d area (half.y () * half.z (), half.x () * half.z (), half.x () * half.y ());
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    for (int i = 0; i < n; ++i)
    {
      const double pick = rawUniform (rng) * area.sum ();
      const int axis = pick < area.x () ? 0 : (pick < area.x () + area.y () ? 1 : 2);
      const double side = rawUniform (rng) < 0.5 ? -1.0 : 1.0;
      Eigen::Vector3d p, normal = Eigen::Vector3d::Zero ();
      for (int a = 0; a < 3; ++a)
        p[a] = (2.0 * rawUniform (rng) - 1.0) * half[a];
      p[axis] = side * half[axis];
      normal[axis] = side;
      cloud->push_back (makePoint (p, normal));
    }
    return cloud;
  };
  return s;
}

namespace {

/// A solid \a body (its whole surface area \a body_area) and a box of half extents \a half
/// centred at \a centre: their union, or with \a subtract the body minus the box. Each part is
/// drawn in proportion to its whole area, then the samples not on the result dropped (the box's
/// inside the body, for the difference, kept with their normals reversed to face out of the solid).
Shape
solidAndBox (const std::string& name, const Shape& body, double body_area, const Eigen::Vector3d& half,
             const Eigen::Vector3d& centre, bool subtract)
{
  const Shape part = box (half);
  Shape s;
  s.name = name;
  s.sdf = [body, part, centre, subtract] (const Eigen::Vector3d& x) {
    return subtract ? std::max (body.sdf (x), -part.sdf (x - centre)) : std::min (body.sdf (x), part.sdf (x - centre));
  };
  s.sample = [body, part, centre, body_area, half, subtract] (int n, std::uint32_t seed) {
    const double a_box = 8.0 * (half.x () * half.y () + half.y () * half.z () + half.x () * half.z ());
    const int n_body = static_cast<int> (std::lround (n * body_area / (body_area + a_box)));
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    const auto on_body = body.sample (n_body, seed); // held: a range-for over *sample () dangles
    const auto on_box = part.sample (n - n_body, seed + 1);
    for (const auto& p : *on_body)
      if (part.sdf (p.getVector3fMap ().cast<double> () - centre) > 0.0)
        cloud->push_back (p);
    for (auto p : *on_box)
    {
      p.getVector3fMap () += centre.cast<float> ();
      const double in_body = body.sdf (p.getVector3fMap ().cast<double> ());
      if (subtract ? in_body < 0.0 : in_body > 0.0)
      {
        if (subtract)
          p.getNormalVector3fMap () *= -1.f;
        cloud->push_back (p);
      }
    }
    return cloud;
  };
  return s;
}

/// A ball of \a radius at the origin and a box (solidAndBox).
Shape
ballAndBox (const std::string& name, double radius, const Eigen::Vector3d& half, const Eigen::Vector3d& centre,
            bool subtract)
{
  return solidAndBox (name, sphere (radius), 4.0 * kPi * radius * radius, half, centre, subtract);
}

} // namespace

Shape
sphereWithFin (double radius, const Eigen::Vector3d& fin_half)
{
  return ballAndBox ("sphere with fin", radius, fin_half, Eigen::Vector3d::Zero (), false);
}

Shape
sphereWithSlot (double radius, double gap)
{
  return ballAndBox ("sphere with slot", radius, Eigen::Vector3d (0.6 * radius, 1.2 * radius, 0.5 * gap),
                    Eigen::Vector3d (0.6 * radius, 0.0, 0.0), true);
}

Shape
sphereWithVoid (double radius, double thickness)
{
  Shape s = ballAndBox ("sphere with void", radius, Eigen::Vector3d (0.5 * radius, 0.5 * radius, 0.5 * thickness),
                        Eigen::Vector3d::Zero (), true);
  s.volume = 4.0 / 3.0 * kPi * radius * radius * radius - radius * radius * thickness;
  s.genus = 0;
  return s;
}

Shape
cup (double floor)
{
  // The well's bottom at z = floor - 0.6; the outer box's surface area 6 x 1.2 x 1.2.
  Shape s = solidAndBox ("cup", box (Eigen::Vector3d (0.6, 0.6, 0.6)), 8.64, Eigen::Vector3d (0.3, 0.3, 0.6),
                         Eigen::Vector3d (0.0, 0.0, floor), true);
  s.volume = 1.728 - 0.36 * (1.2 - floor);
  return s;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
dropNormals (const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  for (const auto& p : cloud)
    out->emplace_back (p.x, p.y, p.z);
  return out;
}

pcl::PointCloud<pcl::PointNormal>::Ptr
scrambleOrientation (const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (cloud);
  for (std::size_t i = 1; i < out->size (); i += 2)
    (*out)[i].getNormalVector3fMap () *= -1.f;
  return out;
}

pcl::PointCloud<pcl::PointNormal>::Ptr
addNoise (const pcl::PointCloud<pcl::PointNormal>& cloud, double sigma, std::uint32_t seed)
{
  std::mt19937 rng (seed);
  const auto g = [sigma] (std::mt19937& r) { return sigma * rawNormal (r); };
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (cloud);
  for (auto& p : *out)
  {
    const double amount = g (rng); // two statements: the draws in a fixed order
    const Eigen::Vector3d direction = rawDirection (rng);
    p.getVector3fMap () += (amount * direction).cast<float> ();
  }
  return out;
}

SurfaceError
surfaceError (const numerics::IndexedMesh& mesh, const Shape& shape)
{
  SurfaceError e;
  if (mesh.vertices.empty ())
  {
    e.mean = e.max = std::numeric_limits<double>::infinity ();
    return e;
  }
  double sum = 0.0;
  for (const auto& v : mesh.vertices)
  {
    const double d = std::abs (shape.sdf (v));
    sum += d;
    e.max = std::max (e.max, d);
  }
  e.mean = sum / static_cast<double> (mesh.vertices.size ());
  return e;
}

void
expectClosedManifold (const numerics::MeshTopology& topo, int genus)
{
  EXPECT_GT (topo.faces, 0u);
  EXPECT_EQ (topo.boundary_edges, 0u);
  EXPECT_EQ (topo.non_manifold_edges, 0u);
  EXPECT_EQ (topo.non_manifold_vertices, 0u);
  EXPECT_EQ (topo.inconsistent_edges, 0u);
  EXPECT_EQ (topo.components, 1u);
  EXPECT_EQ (topo.euler, 2 - 2 * genus);
  EXPECT_GT (topo.signed_volume, 0.0) << "normals must point outward";
}

namespace {

void
boundingBox (const pcl::PointCloud<pcl::PointNormal>& cloud, Eigen::Vector3d& lo, Eigen::Vector3d& hi)
{
  lo = cloud[0].getVector3fMap ().cast<double> ();
  hi = lo;
  for (const auto& p : cloud)
  {
    lo = lo.cwiseMin (p.getVector3fMap ().cast<double> ());
    hi = hi.cwiseMax (p.getVector3fMap ().cast<double> ());
  }
}

} // namespace

pcl::PointCloud<pcl::PointNormal>::Ptr
addOutliers (const pcl::PointCloud<pcl::PointNormal>& cloud, double fraction, std::uint32_t seed)
{
  std::mt19937 rng (seed);
  Eigen::Vector3d lo, hi;
  boundingBox (cloud, lo, hi);
  const Eigen::Vector3d pad = 0.1 * (hi - lo);
  lo -= pad;
  hi += pad;
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (cloud);
  const int count = static_cast<int> (std::lround (fraction * static_cast<double> (cloud.size ())));
  for (int i = 0; i < count; ++i)
  {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a)
      p[a] = lo[a] + rawUniform (rng) * (hi[a] - lo[a]);
    out->push_back (makePoint (p, rawDirection (rng)));
  }
  out->width = static_cast<std::uint32_t> (out->size ());
  out->height = 1;
  return out;
}

pcl::PointCloud<pcl::PointNormal>::Ptr
addStrays (const pcl::PointCloud<pcl::PointNormal>& cloud, int count, double distance, std::uint32_t seed)
{
  std::mt19937 rng (seed);
  Eigen::Vector3d lo, hi;
  boundingBox (cloud, lo, hi);
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double diagonal = (hi - lo).norm ();
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (cloud);
  for (int i = 0; i < count; ++i)
  {
    const Eigen::Vector3d where = rawDirection (rng); // two statements: the draws in a fixed order
    out->push_back (makePoint (centre + distance * diagonal * where, rawDirection (rng)));
  }
  out->width = static_cast<std::uint32_t> (out->size ());
  out->height = 1;
  return out;
}

} // namespace test
} // namespace pcl_ext
