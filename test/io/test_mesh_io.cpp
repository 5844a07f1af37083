// SPDX-License-Identifier: BSD-3-Clause
// The mesh reader and writer of pcl_ext_io: OFF parsing, every format round trip, double
// coordinates far from the origin, and atomic output (no file, no temporary left on failure).
#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>

#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <csignal>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::Status;

namespace {

constexpr double kFloatRel = 1e-6;        ///< relative tolerance of float32 vertex coordinates
constexpr double kTileOffset = 6.0e5;     ///< a LiDAR tile's easting, metres
constexpr double kMillimetre = 1e-3;

std::string
tempPath (const std::string& name)
{
  return ::testing::TempDir () + "/mesh_io_" + std::to_string (::getpid ()) + "_" + name;
}

void
write (const std::string& path, const std::string& text)
{
  std::ofstream f (path, std::ios::binary);
  f << text;
  ASSERT_TRUE (f.good ());
}

/// Files in the directory of \a path whose name starts with the name of \a path.
std::size_t
siblingsOf (const std::string& path)
{
  std::size_t n = 0;
  const fs::path p (path);
  for (const auto& e : fs::directory_iterator (p.parent_path ()))
    if (e.path ().filename ().string ().rfind (p.filename ().string (), 0) == 0)
      ++n;
  return n;
}

/// A unit square pyramid: 5 vertices, a quad base and four triangles (closed, 6 triangles).
const char* kPyramidOff = "OFF\n# a comment\n5 5 0\n"
                          "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n"
                          "4 0 3 2 1\n3 0 1 4\n3 1 2 4\n3 2 3 4\n3 3 0 4\n";

pcl::PolygonMesh
pyramidAt (const Eigen::Vector3d& shift, Eigen::Vector3d& origin)
{
  IndexedMesh m;
  const std::string path = tempPath ("pyr.off");
  write (path, kPyramidOff);
  EXPECT_TRUE (pcl_ext::io::readOFF (path, m).ok);
  fs::remove (path);
  origin = shift;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (const auto& v : m.vertices)
    cloud.push_back (pcl::PointXYZ (static_cast<float> (v.x ()), static_cast<float> (v.y ()), static_cast<float> (v.z ())));
  pcl::PolygonMesh pm;
  pcl::toPCLPointCloud2 (cloud, pm.cloud);
  for (const auto& t : m.triangles)
  {
    pcl::Vertices f;
    f.vertices = {t[0], t[1], t[2]};
    pm.polygons.push_back (f);
  }
  return pm;
}

} // namespace

TEST (ReadOFF, CommentsPolygonsAndColours)
{
  const std::string path = tempPath ("a.off");
  write (path, kPyramidOff);
  IndexedMesh m;
  const Status s = pcl_ext::io::readOFF (path, m);
  ASSERT_TRUE (s.ok) << s.message;
  EXPECT_EQ (m.vertices.size (), 5u);
  EXPECT_EQ (m.triangles.size (), 6u); // the quad fan-triangulated
  const auto topo = pcl_ext::numerics::analyzeMesh (m);
  EXPECT_TRUE (topo.closed ());
  EXPECT_EQ (topo.euler, 2);
  EXPECT_NEAR (topo.signed_volume, 1.0 / 3.0, 1e-12); // outward orientation kept by the fan

  // COFF: the colour values after x y z are ignored.
  write (path, "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n");
  ASSERT_TRUE (pcl_ext::io::readOFF (path, m).ok);
  EXPECT_EQ (m.triangles.size (), 1u);
  EXPECT_DOUBLE_EQ (m.vertices[1].x (), 1.0);
  fs::remove (path);
}

TEST (ReadOFF, MalformedFilesFailWithTheReason)
{
  const std::string path = tempPath ("bad.off");
  IndexedMesh m;
  const std::vector<std::pair<std::string, std::string>> cases = {
    {"", "is empty"},
    {"PLY\n3 1 0\n", "not an OFF file"},
    {"OFF\n3 1 0\n0 0 0\n1 0 0\n", "file ends after 2 of 3 vertices"},
    {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "bad vertex index"},
    {"OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "bad vertex"},
  };
  for (const auto& c : cases)
  {
    write (path, c.first);
    const Status s = pcl_ext::io::readOFF (path, m);
    EXPECT_FALSE (s.ok) << c.first;
    EXPECT_NE (s.message.find (c.second), std::string::npos) << s.message;
    EXPECT_TRUE (m.triangles.empty ());
  }
  fs::remove (path);
  EXPECT_FALSE (pcl_ext::io::readOFF (path, m).ok); // missing
  // Found by fuzzing: counts the file cannot hold were allocated first (out of memory): 10^14
  // declared vertices, a face of 4.6e15 vertices on a short line.
  const std::pair<std::string, std::string> huge[] = {
      {"OFF\n100000000000000 1 0\n0 0 0\n", "can hold"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4666666666666666 0 1 2\n", "bad face at line 6"}};
  for (const auto& [content, reason] : huge)
  {
    const std::string file = tempPath ("huge.off");
    write (file, content);
    IndexedMesh mesh;
    const Status st = pcl_ext::io::readOFF (file, mesh);
    EXPECT_FALSE (st.ok);
    EXPECT_NE (st.message.find (reason), std::string::npos) << st.message;
    fs::remove (file);
  }
}

TEST (SaveMesh, EveryFormatRoundTrips)
{
  Eigen::Vector3d origin;
  const pcl::PolygonMesh pm = pyramidAt (Eigen::Vector3d::Zero (), origin);
  for (const std::string ext : {".ply", ".obj", ".vtk", ".stl", ".off"})
  {
    const std::string path = tempPath ("rt" + ext);
    const Status w = pcl_ext::io::saveMesh (path, pm);
    if (ext == ".off")
    {
      // No OFF writer: refused with the reason, and nothing is left behind.
      EXPECT_FALSE (w.ok);
      EXPECT_NE (w.message.find ("unknown output extension"), std::string::npos) << w.message;
      EXPECT_EQ (siblingsOf (path), 0u);
      continue;
    }
    ASSERT_TRUE (w.ok) << ext << ": " << w.message;
    EXPECT_EQ (siblingsOf (path), 1u) << "temporary file left beside " << path;
    IndexedMesh back;
    const Status r = pcl_ext::io::loadMesh (path, back);
    ASSERT_TRUE (r.ok) << ext << ": " << r.message;
    const auto topo = pcl_ext::numerics::analyzeMesh (back);
    EXPECT_EQ (topo.faces, 6u) << ext;
    // STL stores a triangle soup: PCL's reader merges the corners, the volume survives anyway.
    EXPECT_NEAR (topo.signed_volume, 1.0 / 3.0, 1.0 / 3.0 * kFloatRel) << ext;
    EXPECT_NEAR (pcl_ext::numerics::boundingBoxDiagonal (back), std::sqrt (3.0), kFloatRel) << ext;
    fs::remove (path);
  }
}

TEST (SaveMesh, PlyKeepsDoubleCoordinatesFarFromTheOrigin)
{
  // The mesh holds coordinates relative to a LiDAR tile's origin; the PLY must hold the world
  // coordinates to the millimetre (float32 at 6e5 m is 6 cm coarse).
  Eigen::Vector3d origin;
  const pcl::PolygonMesh pm = pyramidAt (Eigen::Vector3d (kTileOffset + 0.123, 2 * kTileOffset + 0.456, 10.0), origin);
  const std::string path = tempPath ("far.ply");
  const Status w = pcl_ext::io::saveMesh (path, pm, origin);
  ASSERT_TRUE (w.ok) << w.message;
  pcl_ext::io::LoadedCloud back;
  const Status r = pcl_ext::io::loadCloud (path, false, back);
  ASSERT_TRUE (r.ok) << r.message;
  ASSERT_EQ (back.points, 5u);
  const Eigen::Vector3d apex = back.origin + back.xyz->points[4].getVector3fMap ().cast<double> ();
  EXPECT_NEAR (apex.x (), origin.x () + 0.5, kMillimetre);
  EXPECT_NEAR (apex.y (), origin.y () + 0.5, kMillimetre);
  EXPECT_NEAR (apex.z (), origin.z () + 1.0, kMillimetre);
  // The mesh reader too: double properties are read as double, not as zeros.
  IndexedMesh mesh;
  const Status m = pcl_ext::io::loadMesh (path, mesh);
  ASSERT_TRUE (m.ok) << m.message;
  ASSERT_EQ (mesh.vertices.size (), 5u);
  EXPECT_EQ (mesh.triangles.size (), 6u);
  EXPECT_NEAR (mesh.vertices[4].x (), origin.x () + 0.5, kMillimetre);
  EXPECT_NEAR (mesh.vertices[4].y (), origin.y () + 0.5, kMillimetre);
  EXPECT_NEAR (mesh.vertices[4].z (), origin.z () + 1.0, kMillimetre);
  fs::remove (path);
}

TEST (SaveMesh, ColoursAndScalarFieldsSurvivePlyAndVtk)
{
  // A pyramid with PCL's packed rgb and two float fields (as vertex_attributes.h writes them),
  // far from the origin: PLY (binary, double x y z) and VTK (ASCII, double POINTS) keep them all.
  Eigen::Vector3d origin;
  const pcl::PolygonMesh plain = pyramidAt (Eigen::Vector3d (kTileOffset + 0.123, 10.0, 20.0), origin);
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2 (plain.cloud, xyz);
  pcl::PointCloud<pcl::PointXYZRGBNormal> v;
  pcl::copyPointCloud (xyz, v);
  pcl::PointCloud<pcl::Intensity> extra;
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    v[i].normal_x = v[i].normal_y = 0.f;
    v[i].normal_z = 1.f;
    v[i].curvature = 0.f;
    v[i].r = static_cast<std::uint8_t> (40 * i + 1);
    v[i].g = static_cast<std::uint8_t> (200 - 30 * i);
    v[i].b = static_cast<std::uint8_t> (7 * i);
    pcl::Intensity p;
    p.intensity = 0.25f * static_cast<float> (i) + 0.5f;
    extra.push_back (p);
  }
  pcl::PolygonMesh pm;
  pm.polygons = plain.polygons;
  pcl::PCLPointCloud2 a, b;
  pcl::toPCLPointCloud2 (v, a);
  pcl::toPCLPointCloud2 (extra, b);
  pcl::concatenateFields (a, b, pm.cloud);
  for (const std::string ext : {".ply", ".vtk"})
  {
    const std::string path = tempPath ("attributes" + ext);
    const Status w = pcl_ext::io::saveMesh (path, pm, origin);
    ASSERT_TRUE (w.ok) << ext << ": " << w.message;
    std::ifstream in (path, std::ios::binary);
    const std::string text ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    if (ext == ".vtk")
    {
      EXPECT_NE (text.find ("POINTS 5 double"), std::string::npos);
      EXPECT_NE (text.find ("COLOR_SCALARS RGB 3"), std::string::npos);
      EXPECT_NE (text.find ("SCALARS intensity float 1"), std::string::npos);
      EXPECT_NE (text.find ("NORMALS Normals float"), std::string::npos);
    }
    else
    {
      for (const char* header : {"property double x", "property uchar red", "property uchar green", "property uchar blue",
                                 "property float intensity", "property float nx"})
        EXPECT_NE (text.find (header), std::string::npos) << header;
    }
    pcl::PolygonMesh back;
    const Status r = pcl_ext::io::loadPolygonMesh (path, back);
    ASSERT_TRUE (r.ok) << ext << ": " << r.message;
    ASSERT_EQ (back.cloud.width * back.cloud.height, 5u) << ext;
    EXPECT_EQ (back.polygons.size (), pm.polygons.size ()) << ext;
    pcl::PointCloud<pcl::PointXYZRGB> c;
    pcl::fromPCLPointCloud2 (back.cloud, c);
    for (std::size_t i = 0; i < v.size (); ++i)
    {
      EXPECT_EQ (c[i].r, v[i].r) << ext << " vertex " << i;
      EXPECT_EQ (c[i].g, v[i].g) << ext << " vertex " << i;
      EXPECT_EQ (c[i].b, v[i].b) << ext << " vertex " << i;
    }
    if (ext == ".ply")
    {
      pcl::PointCloud<pcl::Intensity> ib;
      pcl::fromPCLPointCloud2 (back.cloud, ib);
      for (std::size_t i = 0; i < extra.size (); ++i)
        EXPECT_EQ (ib[i].intensity, extra[i].intensity) << "vertex " << i;
      // Through the cloud reader too: colours and intensity, and the coordinates to the millimetre.
      pcl_ext::io::LoadedCloud cloud;
      ASSERT_TRUE (pcl_ext::io::loadCloud (path, false, cloud).ok);
      ASSERT_EQ (cloud.rgb.size (), 5u);
      ASSERT_EQ (cloud.intensity.size (), 5u);
      for (std::size_t i = 0; i < v.size (); ++i)
      {
        EXPECT_EQ (cloud.rgb[i], v[i].rgba & 0x00ffffffu) << "vertex " << i;
        EXPECT_EQ (cloud.intensity[i], extra[i].intensity) << "vertex " << i;
      }
      EXPECT_NEAR (cloud.origin.x () + cloud.xyz->points[4].x, origin.x () + 0.5, kMillimetre);
    }
    fs::remove (path);
  }
}

TEST (AtomicOutput, NothingAppearsUnlessCommitted)
{
  const std::string path = tempPath ("atomic.ply");
  {
    pcl_ext::io::AtomicOutput out (path);
    ASSERT_TRUE (out.open ().ok);
    EXPECT_TRUE (fs::exists (out.temporaryPath ()));
    EXPECT_FALSE (fs::exists (path));
  } // destroyed uncommitted: the temporary is removed
  EXPECT_EQ (siblingsOf (path), 0u);
  {
    pcl_ext::io::AtomicOutput out (path);
    ASSERT_TRUE (out.open ().ok);
    write (out.writePath (), "written");
    EXPECT_EQ (fs::file_size (out.temporaryPath ()), 0u) << "the temporary file is filled by commit()";
    ASSERT_TRUE (out.commit ().ok);
  }
  EXPECT_TRUE (fs::exists (path));
  EXPECT_EQ (siblingsOf (path), 1u);
  {
    std::ifstream in (path);
    std::string text;
    std::getline (in, text);
    EXPECT_EQ (text, "written");
  }
  fs::remove (path);

  // An output directory that does not exist fails at open(), with the path in the message.
  pcl_ext::io::AtomicOutput bad (tempPath ("no_such_dir") + "/x.ply");
  const Status s = bad.open ();
  EXPECT_FALSE (s.ok);
  EXPECT_NE (s.message.find ("cannot write output"), std::string::npos) << s.message;
}

TEST (AtomicOutput, DirectoryAndLongNames)
{
  // A final path that is a directory fails at open(), before any work.
  const std::string dir = tempPath ("a_directory.ply");
  fs::create_directory (dir);
  pcl_ext::io::AtomicOutput out (dir);
  const Status s = out.open ();
  EXPECT_FALSE (s.ok);
  EXPECT_NE (s.message.find ("is a directory"), std::string::npos) << s.message;
  fs::remove (dir);

  // A name of 250 characters: OUTPUT.tmp-<pid> would exceed the 255 of the file system.
  const std::string prefix = tempPath ("");
  const std::string name = std::string (250 - 4, 'n') + ".ply";
  const std::string path = (fs::path (prefix).parent_path () / name).string ();
  Eigen::Vector3d origin;
  const Status w = pcl_ext::io::saveMesh (path, pyramidAt (Eigen::Vector3d::Zero (), origin));
  ASSERT_TRUE (w.ok) << w.message;
  EXPECT_TRUE (fs::exists (path));
  std::size_t left = 0;
  for (const auto& e : fs::directory_iterator (fs::path (path).parent_path ()))
    left += e.path ().filename ().string ().rfind (".pcl_ext-", 0) == 0;
  EXPECT_EQ (left, 0u) << "temporary file left";
  fs::remove (path);
}

namespace {

/// A mesh whose every file is larger than kFileLimit: a strip of 40 000 triangles.
pcl::PolygonMesh
largeMesh ()
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::PolygonMesh pm;
  for (int i = 0; i < 20002; ++i)
    cloud.push_back (pcl::PointXYZ (0.001f * static_cast<float> (i / 2), static_cast<float> (i % 2), 0.25f));
  for (int i = 0; i + 2 < 20002; ++i)
  {
    pcl::Vertices f;
    f.vertices = {i, i + 1, i + 2};
    pm.polygons.push_back (f);
  }
  pcl::toPCLPointCloud2 (cloud, pm.cloud);
  return pm;
}

constexpr rlim_t kFileLimit = 64 * 1024; ///< bytes: RLIMIT_FSIZE in the test, a stand-in for a full disk

/// RLIMIT_FSIZE lowered for the scope (writes past it fail with EFBIG, SIGXFSZ ignored), as a full
/// disk fails them with ENOSPC: the writers do not see either (issue 11: a truncated mesh, exit 0).
struct FileSizeLimit
{
  rlimit old{};
  void (*old_handler) (int) = nullptr;
  FileSizeLimit ()
  {
    getrlimit (RLIMIT_FSIZE, &old);
    old_handler = std::signal (SIGXFSZ, SIG_IGN);
    rlimit lim = old;
    lim.rlim_cur = kFileLimit;
    setrlimit (RLIMIT_FSIZE, &lim);
  }
  ~FileSizeLimit ()
  {
    setrlimit (RLIMIT_FSIZE, &old);
    std::signal (SIGXFSZ, old_handler);
  }
};

} // namespace

TEST (AtomicOutput, AFileSystemThatRefusesTheWriteLeavesNoFile)
{
  const pcl::PolygonMesh pm = largeMesh ();
  for (const std::string ext : {".ply", ".obj", ".vtk", ".stl"})
  {
    const std::string path = tempPath ("limited" + ext);
    Status w;
    {
      const FileSizeLimit limit;
      w = pcl_ext::io::saveMesh (path, pm);
    }
    EXPECT_FALSE (w.ok) << ext << ": a file larger than the limit was reported written";
    // The reason when the AtomicOutput catches it; VTK's STL writer notices by itself.
    EXPECT_TRUE (w.message.find ("File too large") != std::string::npos || (ext == ".stl" && !w.message.empty ()))
        << ext << ": " << w.message;
    EXPECT_EQ (siblingsOf (path), 0u) << ext << ": a partial file or a temporary is left";
    // Without the limit the same mesh is written whole.
    ASSERT_TRUE (pcl_ext::io::saveMesh (path, pm).ok) << ext;
    EXPECT_GT (fs::file_size (path), kFileLimit) << ext;
    fs::remove (path);
  }
  pcl_ext::numerics::SampledCloud samples;
  for (int i = 0; i < 20000; ++i)
  {
    samples.points.emplace_back (0.001f * static_cast<float> (i), 1.f, 2.f);
    samples.normals.emplace_back (0.f, 0.f, 1.f);
  }
  for (const std::string ext : {".pcd", ".ply", ".xyz"})
  {
    const std::string path = tempPath ("samples" + ext);
    Status w;
    {
      const FileSizeLimit limit;
      w = pcl_ext::io::saveSamples (path, samples, true);
    }
    EXPECT_FALSE (w.ok) << ext;
    EXPECT_EQ (siblingsOf (path), 0u) << ext;
  }
}
