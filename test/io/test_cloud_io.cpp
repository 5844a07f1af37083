// SPDX-License-Identifier: BSD-3-Clause
// The tools' reader on files as other tools write them: every numeric PLY/PCD property type, ASCII
// and binary of both byte orders, extra properties, and coordinates far from the origin. The files
// are written byte by byte here (not by PCL's writers, whose choices would hide the reader's).
#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using pcl_ext::io::LoadedCloud;

namespace {

/** The reader, failing the test on an error. */
LoadedCloud loadCloud (const std::string& path, bool use_normals)
{
  LoadedCloud c;
  const pcl_ext::numerics::Status s = pcl_ext::io::loadCloud (path, use_normals, c);
  EXPECT_TRUE (s.ok) << path << ": " << s.message;
  return c;
}

constexpr double kFloatRel = 1e-6;   ///< relative tolerance of float32 values
constexpr double kTileOffset = 6.0e5; ///< a LiDAR tile's easting, metres
constexpr double kMillimetre = 1e-3;

/// Eight points of a small box with exact outward-ish normals; values exact in every type below.
struct Reference
{
  std::vector<std::array<double, 3>> p, n;
  Reference ()
  {
    for (int i = 0; i < 8; ++i)
    {
      const double x = (i & 1) ? 3 : -2, y = (i & 2) ? 5 : -1, z = (i & 4) ? 7 : -4;
      p.push_back ({x, y, z});
      const double len = std::sqrt (3.0);
      n.push_back ({(x > 0 ? 1 : -1) / len, (y > 0 ? 1 : -1) / len, (z > 0 ? 1 : -1) / len});
    }
  }
};

std::string
tempPath (const std::string& name)
{
  return ::testing::TempDir () + "/cloud_io_" + std::to_string (::getpid ()) + "_" + name;
}

template <typename T> void
put (std::string& out, T v, bool big_endian)
{
  char buf[sizeof (T)];
  std::memcpy (buf, &v, sizeof (T));
  if (big_endian) // the test machine is little-endian (x86-64)
    std::reverse (buf, buf + sizeof (T));
  out.append (buf, sizeof (T));
}

void
write (const std::string& path, const std::string& bytes)
{
  std::ofstream f (path, std::ios::binary);
  f << bytes;
  ASSERT_TRUE (f.good ());
}

/// The points of \a c (world = cloud + origin) against the reference.
void
expectPoints (const LoadedCloud& c, const Reference& ref, bool normals, const Eigen::Vector3d& shift,
              double tolerance)
{
  ASSERT_EQ (c.points, ref.p.size ());
  ASSERT_EQ (c.finite_points, ref.p.size ());
  EXPECT_EQ (c.normal_fields, normals);
  EXPECT_EQ (c.valid_normals, normals ? ref.p.size () : 0u);
  for (std::size_t i = 0; i < ref.p.size (); ++i)
  {
    Eigen::Vector3d q;
    Eigen::Vector3d nrm = Eigen::Vector3d::Zero ();
    if (c.with_normals)
    {
      const auto& pt = (*c.with_normals)[i];
      q = Eigen::Vector3d (pt.x, pt.y, pt.z);
      nrm = Eigen::Vector3d (pt.normal_x, pt.normal_y, pt.normal_z);
    }
    else
    {
      ASSERT_TRUE (c.xyz);
      const auto& pt = (*c.xyz)[i];
      q = Eigen::Vector3d (pt.x, pt.y, pt.z);
    }
    q += c.origin;
    for (int a = 0; a < 3; ++a)
    {
      EXPECT_NEAR (q[a], ref.p[i][a] + shift[a], tolerance) << "point " << i << " axis " << a;
      if (normals)
      {
        EXPECT_NEAR (nrm[a], ref.n[i][a], kFloatRel) << "normal " << i << " axis " << a;
      }
    }
  }
}

/// Binary PLY with the given property types of x y z (and nx ny nz), plus extra properties.
template <typename C, typename N> std::string
binaryPly (const Reference& ref, const char* ctype, const char* ntype, bool big_endian, bool with_normals,
           const Eigen::Vector3d& shift = Eigen::Vector3d::Zero ())
{
  std::ostringstream h;
  h << "ply\nformat " << (big_endian ? "binary_big_endian" : "binary_little_endian") << " 1.0\n"
    << "comment written by another tool\nelement vertex " << ref.p.size () << "\n"
    << "property " << ctype << " x\nproperty " << ctype << " y\nproperty " << ctype << " z\n";
  if (with_normals)
    h << "property " << ntype << " nx\nproperty " << ntype << " ny\nproperty " << ntype << " nz\n";
  h << "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty int label\n"
    << "element face 0\nproperty list uchar int vertex_indices\nend_header\n";
  std::string out = h.str ();
  for (std::size_t i = 0; i < ref.p.size (); ++i)
  {
    for (int a = 0; a < 3; ++a)
      put<C> (out, static_cast<C> (ref.p[i][a] + shift[a]), big_endian);
    if (with_normals)
      for (int a = 0; a < 3; ++a)
        put<N> (out, static_cast<N> (ref.n[i][a]), big_endian);
    put<std::uint8_t> (out, 200, big_endian);
    put<std::uint8_t> (out, 10, big_endian);
    put<std::uint8_t> (out, 99, big_endian);
    put<std::int32_t> (out, 1000 + static_cast<std::int32_t> (i), big_endian);
  }
  return out;
}

} // namespace

TEST (CloudIO, BinaryPlyDoubleCoordinatesAndNormalsWithColourAndLabel)
{
  const Reference ref;
  const std::string path = tempPath ("double.ply");
  write (path, binaryPly<double, double> (ref, "double", "double", false, true));
  const LoadedCloud c = loadCloud (path, true);
  expectPoints (c, ref, true, Eigen::Vector3d::Zero (), 1e-9);
  EXPECT_NE (c.ignored_fields.find ("label"), std::string::npos) << c.ignored_fields;
  EXPECT_TRUE (c.origin.isZero ());
  std::remove (path.c_str ());
}

TEST (CloudIO, BinaryBigEndianPlyFloat64AndFloat32)
{
  const Reference ref;
  const std::string path = tempPath ("big.ply");
  write (path, binaryPly<double, float> (ref, "float64", "float32", true, true));
  expectPoints (loadCloud (path, true), ref, true, Eigen::Vector3d::Zero (), 1e-9);
  std::remove (path.c_str ());
}

TEST (CloudIO, BinaryPlyIntegerCoordinatesOfEverySize)
{
  const Reference ref;
  const std::string paths[] = {tempPath ("i8.ply"), tempPath ("i16.ply"), tempPath ("i32.ply"),
                               tempPath ("u16.ply")};
  Reference positive = ref; // unsigned types: shift the box into positive values
  for (auto& p : positive.p)
    for (double& v : p)
      v += 10.0;
  write (paths[0], binaryPly<std::int8_t, float> (ref, "char", "float", false, false));
  write (paths[1], binaryPly<std::int16_t, float> (ref, "short", "float", true, false));
  write (paths[2], binaryPly<std::int32_t, float> (ref, "int32", "float", false, false));
  write (paths[3], binaryPly<std::uint16_t, float> (positive, "ushort", "float", false, false));
  for (int k = 0; k < 3; ++k)
    expectPoints (loadCloud (paths[k], true), ref, false, Eigen::Vector3d::Zero (), 0.0);
  expectPoints (loadCloud (paths[3], true), positive, false, Eigen::Vector3d::Zero (), 0.0);
  for (const auto& p : paths)
    std::remove (p.c_str ());
}

TEST (CloudIO, AsciiPlyWithDoubleAndExtraProperties)
{
  const Reference ref;
  std::ostringstream f;
  f << "ply\nformat ascii 1.0\nelement vertex 8\nproperty double x\nproperty double y\nproperty double z\n"
    << "property float intensity\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar label\n"
    << "end_header\n";
  f.precision (17);
  for (std::size_t i = 0; i < 8; ++i)
    f << ref.p[i][0] << ' ' << ref.p[i][1] << ' ' << ref.p[i][2] << ' ' << 0.5 + 0.25 * i << ' ' << ref.n[i][0] << ' '
      << ref.n[i][1] << ' ' << ref.n[i][2] << " 3\n";
  const std::string path = tempPath ("ascii.ply");
  write (path, f.str ());
  const LoadedCloud c = loadCloud (path, true);
  expectPoints (c, ref, true, Eigen::Vector3d::Zero (), 1e-9);
  // The intensity is read (it goes onto the mesh), the label ignored and said so; no colours.
  ASSERT_EQ (c.intensity.size (), 8u);
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_EQ (c.intensity[i], static_cast<float> (0.5 + 0.25 * i));
  EXPECT_EQ (c.ignored_fields, "label");
  EXPECT_TRUE (c.rgb.empty ());
  std::remove (path.c_str ());
}

TEST (CloudIO, PcdAsciiBinaryAndCompressedWithDoubleAndIntegerFields)
{
  const Reference ref;
  // ascii, x y z as F8, normals F4, an extra U1 field.
  {
    std::ostringstream f;
    f << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z label\nSIZE 8 8 8 4 4 4 1\n"
      << "TYPE F F F F F F U\nCOUNT 1 1 1 1 1 1 1\nWIDTH 8\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 8\nDATA ascii\n";
    f.precision (17);
    for (std::size_t i = 0; i < 8; ++i)
      f << ref.p[i][0] << ' ' << ref.p[i][1] << ' ' << ref.p[i][2] << ' ' << ref.n[i][0] << ' ' << ref.n[i][1]
        << ' ' << ref.n[i][2] << " 3\n";
    const std::string path = tempPath ("ascii.pcd");
    write (path, f.str ());
    expectPoints (loadCloud (path, true), ref, true, Eigen::Vector3d::Zero (), 1e-9);
    std::remove (path.c_str ());
  }
  // binary, x y z as I2 (int16), no normals.
  {
    std::string f = "VERSION 0.7\nFIELDS x y z\nSIZE 2 2 2\nTYPE I I I\nCOUNT 1 1 1\nWIDTH 8\nHEIGHT 1\n"
                    "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 8\nDATA binary\n";
    for (const auto& p : ref.p)
      for (double v : p)
        put<std::int16_t> (f, static_cast<std::int16_t> (v), false);
    const std::string path = tempPath ("binary.pcd");
    write (path, f);
    expectPoints (loadCloud (path, true), ref, false, Eigen::Vector3d::Zero (), 0.0);
    std::remove (path.c_str ());
  }
  // binary_compressed, x y z normals as F8 (through PCL's writer: the LZF body is PCL's format).
  {
    pcl::PCLPointCloud2 blob;
    const char* names[6] = {"x", "y", "z", "normal_x", "normal_y", "normal_z"};
    for (int k = 0; k < 6; ++k)
    {
      pcl::PCLPointField f;
      f.name = names[k];
      f.offset = 8 * k;
      f.datatype = pcl::PCLPointField::FLOAT64;
      f.count = 1;
      blob.fields.push_back (f);
    }
    blob.width = 8;
    blob.height = 1;
    blob.point_step = 48;
    blob.row_step = 48 * 8;
    blob.is_dense = true;
    blob.data.resize (blob.row_step);
    for (std::size_t i = 0; i < 8; ++i)
      for (int k = 0; k < 6; ++k)
      {
        const double v = k < 3 ? ref.p[i][k] : ref.n[i][k - 3];
        std::memcpy (blob.data.data () + 48 * i + 8 * k, &v, 8);
      }
    const std::string path = tempPath ("compressed.pcd");
    ASSERT_EQ (pcl::PCDWriter ().writeBinaryCompressed (path, blob), 0);
    expectPoints (loadCloud (path, true), ref, true, Eigen::Vector3d::Zero (), 1e-12);
    std::remove (path.c_str ());
  }
}

TEST (CloudIO, FarFromTheOriginKeepsMillimetres)
{
  // A tile at (6e5, 5e6, 300) m: float32 steps there are 0.06 m and 0.5 m; the reader must shift
  // in double before rounding to float.
  const Reference ref;
  const Eigen::Vector3d shift (kTileOffset + 0.123, 5.0e6 + 0.456, 300.0);
  const std::string ply = tempPath ("tile.ply");
  write (ply, binaryPly<double, float> (ref, "double", "float", false, true, shift));
  const LoadedCloud c = loadCloud (ply, true);
  EXPECT_FALSE (c.origin.isZero ());
  expectPoints (c, ref, true, shift, kMillimetre);
  std::remove (ply.c_str ());

  std::ostringstream text;
  text.precision (17);
  for (const auto& p : ref.p)
    text << p[0] + shift[0] << ' ' << p[1] + shift[1] << ' ' << p[2] + shift[2] << "\n";
  const std::string xyz = tempPath ("tile.xyz");
  write (xyz, text.str ());
  expectPoints (loadCloud (xyz, true), ref, false, shift, kMillimetre);
  std::remove (xyz.c_str ());
  // Double coordinates keep the detail: nothing to say.
  EXPECT_TRUE (c.warnings.empty ());
}

TEST (CloudIO, Float32CoordinatesFarFromTheOriginAreReportedAsLostPrecision)
{
  // The same tile stored as float32: the file itself holds 0.5 m steps at 5e6 m. The points are
  // read as they are, and the user is told (issue 11: "precision lost").
  const Reference ref;
  const Eigen::Vector3d shift (kTileOffset, 5.0e6, 300.0);
  const std::string ply = tempPath ("tile32.ply");
  write (ply, binaryPly<float, float> (ref, "float", "float", false, true, shift));
  const LoadedCloud c = loadCloud (ply, true);
  ASSERT_EQ (c.warnings.size (), 1u);
  EXPECT_NE (c.warnings[0].find ("float32 coordinates reach"), std::string::npos) << c.warnings[0];
  EXPECT_NE (c.warnings[0].find ("0.5 apart"), std::string::npos) << c.warnings[0];
  std::remove (ply.c_str ());
  // Float32 near the origin: no warning.
  write (ply, binaryPly<float, float> (ref, "float", "float", false, true));
  EXPECT_TRUE (loadCloud (ply, true).warnings.empty ());
  std::remove (ply.c_str ());
}

TEST (CloudIO, NearTheOriginNoShift)
{
  const Reference ref;
  const std::string path = tempPath ("near.ply");
  write (path, binaryPly<float, float> (ref, "float", "float", false, true));
  const LoadedCloud c = loadCloud (path, true);
  EXPECT_TRUE (c.origin.isZero ());
  expectPoints (c, ref, true, Eigen::Vector3d::Zero (), 0.0);
  std::remove (path.c_str ());
}

namespace {

/// loadCloud must fail on \a bytes (written as NAME.EXT) with a reason containing \a reason.
void
expectRefused (const std::string& name, const std::string& ext, const std::string& bytes, const std::string& reason)
{
  const std::string path = tempPath (name + ext);
  write (path, bytes);
  LoadedCloud c;
  const pcl_ext::numerics::Status s = pcl_ext::io::loadCloud (path, true, c);
  EXPECT_FALSE (s.ok) << name;
  EXPECT_NE (s.message.find (reason), std::string::npos) << name << ": " << s.message;
  EXPECT_EQ (s.message.find ('\n'), std::string::npos) << name << ": not one line";
  std::remove (path.c_str ());
}

void
expectRefusedPcd (const std::string& name, const std::string& bytes, const std::string& reason)
{
  expectRefused (name, ".pcd", bytes, reason);
}

std::string
pcdHeader (const std::string& width, const std::string& points, const std::string& data,
           const std::string& fields = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n")
{
  return "VERSION 0.7\n" + fields + "WIDTH " + width + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + points +
         "\nDATA " + data + "\n";
}

std::string
floats (int n)
{
  std::string out;
  for (int i = 0; i < 3 * n; ++i)
    put<float> (out, static_cast<float> (i % 7), false);
  return out;
}

} // namespace

TEST (CloudIO, CraftedPcdFilesAreRefusedWithTheReason)
{
  // Issue 11: binary_compressed with both size words 0 crashed PCL (SIGSEGV in readBodyBinary).
  expectRefusedPcd ("zero_compressed", pcdHeader ("8", "8", "binary_compressed") + std::string (8, '\0'),
                    "compressed body has size 0");
  // An uncompressed size of 0xFFFFFFF0 in a 120-byte file: PCL allocated 8.5 GB for 60 s.
  {
    std::string body;
    put<std::uint32_t> (body, 4, false);
    put<std::uint32_t> (body, 0xFFFFFFF0u, false);
    body += "abcd";
    expectRefusedPcd ("huge_uncompressed", pcdHeader ("8", "8", "binary_compressed") + body, "expands to");
  }
  // Declared counts far beyond the data, in every body kind.
  expectRefusedPcd ("huge_binary", pcdHeader ("4000000000", "4000000000", "binary") + floats (8), "declares");
  expectRefusedPcd ("huge_ascii", pcdHeader ("300000000", "300000000", "ascii") + "1 2 3\n", "declares");
  // WIDTH smaller than the data (issue 11: the extra points were dropped without a word).
  expectRefusedPcd ("width_small_binary", pcdHeader ("4", "4", "binary") + floats (8), "smaller than the data");
  expectRefusedPcd ("width_small_ascii", pcdHeader ("2", "2", "ascii") + "1 2 3\n4 5 6\n7 8 9\n", "smaller than the data");
  // And larger: truncated bodies.
  expectRefusedPcd ("truncated_binary", pcdHeader ("8", "8", "binary") + floats (5), "holds 60 bytes");
  expectRefusedPcd ("truncated_ascii", pcdHeader ("3", "3", "ascii") + "1 2 3\n", "holds 1 point lines");
  // Inconsistent or malformed header lines.
  expectRefusedPcd ("points_mismatch", pcdHeader ("8", "9", "binary") + floats (8), "POINTS 9");
  expectRefusedPcd ("negative_width", pcdHeader ("-8", "8", "binary") + floats (8), "WIDTH '-8'");
  expectRefusedPcd ("type_q", pcdHeader ("8", "8", "binary", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nCOUNT 1 1 1\n") + floats (8),
                    "TYPE 'Q'");
  expectRefusedPcd ("size_3", pcdHeader ("8", "8", "binary", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nCOUNT 1 1 1\n") + floats (8),
                    "SIZE '3'");
  expectRefusedPcd ("count_zero", pcdHeader ("8", "8", "binary", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\n") + floats (8),
                    "COUNT '0'");
  expectRefusedPcd ("fields_size_mismatch", pcdHeader ("8", "8", "binary", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\n") + floats (8),
                    "FIELDS, SIZE and TYPE");
  expectRefusedPcd ("no_data", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 8\n", "no DATA line");
  expectRefusedPcd ("data_kind", pcdHeader ("8", "8", "binary_lzma") + floats (8), "DATA 'binary_lzma'");
  // Found by fuzzing: PCL's readHeader threw std::out_of_range out of loadCloud on this header;
  // our reader reports the line that is not a point.
  expectRefusedPcd ("range_check", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 2 1 1\nTYPE I I I\nCOUNT 1 1 1\n"
                    "WIDTH 8\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 8\nDATA ascii\nDATA1\xea-4\n3 -1 -4\n-2 5 -4\n"
                    "3 5 -4\n-2 -1 7\n3 -1 7\n-2 5 7\n3 5 7\n", "body line 1: 'DATA1");
  // Bodies that lie in ways the header check cannot see.
  expectRefusedPcd ("ascii_short_line", pcdHeader ("2", "2", "ascii") + "1 2 3\n4 5\n", "body line 2 has 2 values");
  expectRefusedPcd ("ascii_long_line", pcdHeader ("2", "2", "ascii") + "1 2 3\n4 5 6 7\n", "more values");
  expectRefusedPcd ("ascii_int_range", pcdHeader ("1", "1", "ascii", "FIELDS x y z\nSIZE 1 4 4\nTYPE U F F\nCOUNT 1 1 1\n") +
                    "300 2 3\n", "does not fit field 'x'");
  // A point record beyond PCL's 32-bit point_step (600 fields x COUNT 2^20 x 8 bytes): the
  // product of points and size wrapped before (review: a null copy in binary_compressed).
  {
    std::string names, sizes, types, counts;
    for (int i = 0; i < 600; ++i)
      names += " f" + std::to_string (i), sizes += " 8", types += " F", counts += " 1048576";
    expectRefusedPcd ("point_over_32bit", pcdHeader ("1073741824", "1073741824", "binary_compressed",
                      "FIELDS x y z" + names + "\nSIZE 4 4 4" + sizes + "\nTYPE F F F" + types + "\nCOUNT 1 1 1" +
                      counts + "\n") + std::string ("\x01\0\0\0\0\0\0\0\0", 9), "more than 2^32 - 1");
  }
  expectRefusedPcd ("plus_minus", pcdHeader ("1", "1", "ascii") + "1 +-5 3\n", "'+-5' is not a number");
  {
    std::string body;
    put<std::uint32_t> (body, 8, false);
    put<std::uint32_t> (body, 96, false);
    body += std::string (8, '\xff'); // LZF back references before the start of the output
    expectRefusedPcd ("lzf_garbage", pcdHeader ("8", "8", "binary_compressed") + body, "does not expand");
  }
  // The same header with the right body is read (the checks do not refuse valid files).
  const std::string path = tempPath ("valid.pcd");
  write (path, pcdHeader ("8", "8", "binary") + floats (8));
  const LoadedCloud c = loadCloud (path, true);
  EXPECT_EQ (c.points, 8u);
  std::remove (path.c_str ());
}

TEST (CloudIO, CraftedPlyFilesAreRefusedWithTheReason)
{
  const auto refused = [] (const std::string& name, const std::string& bytes, const std::string& reason) {
    expectRefused (name, ".ply", bytes, reason);
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  // 400 million vertices in 100 bytes: PCL allocated 4.7 GB for 8 s before failing.
  refused ("huge_binary", "ply\nformat binary_little_endian 1.0\nelement vertex 400000000\n" + xyz + "end_header\n" +
           floats (1), "declares 400000000 vertex");
  refused ("huge_ascii", "ply\nformat ascii 1.0\nelement vertex 400000000\n" + xyz + "end_header\n1 2 3\n",
           "declares 400000000 vertex");
  refused ("over_int", "ply\nformat ascii 1.0\nelement vertex 4000000000\n" + xyz + "end_header\n1 2 3\n",
           "no count");
  refused ("faces_beyond", "ply\nformat binary_little_endian 1.0\nelement vertex 2\n" + xyz +
           "element face 100000\nproperty list uchar int vertex_indices\nend_header\n" + floats (2), "face");
  refused ("unknown_type", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty quad x\nend_header\n",
           "property type 'quad'");
  refused ("float_list_count", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n1 0\n",
           "count type");
  refused ("no_format", "ply\nelement vertex 1\n" + xyz + "end_header\n1 2 3\n", "no format line");
  refused ("bad_format", "ply\nformat binary_middle_endian 1.0\nelement vertex 1\n" + xyz + "end_header\n", "format");
  refused ("no_end", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz, "no end_header");
  refused ("not_ply", "plx\nformat ascii 1.0\n", "'ply'");
  // Found by fuzzing: a colour channel without its siblings made PCL's reader assert (abort), a
  // list property in the vertex element made it crash. Ours keeps the points and skips the rest.
  const std::pair<std::string, std::string> cases[] = {
      {"property uchar green\nproperty uchar blue\n", "1 2 3 4 5\n6 7 8 9 10\n"},
      {"property list uchar int vertex_indices\n", "1 2 3 2 4 5\n6 7 8 0\n"}};
  for (const auto& [extra, body] : cases)
  {
    const std::string path = tempPath ("partial.ply");
    write (path, "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + extra + "end_header\n" + body);
    LoadedCloud c;
    const pcl_ext::numerics::Status s = pcl_ext::io::loadCloud (path, true, c);
    ASSERT_TRUE (s.ok) << s.message;
    EXPECT_EQ (c.points, 2u);
    std::remove (path.c_str ());
  }
  // A list whose count runs past the file, a value that is not a number, a body that ends early.
  refused ("list_beyond", "ply\nformat binary_little_endian 1.0\nelement vertex 1\n" + xyz +
           "property list uint int l\nend_header\n" + floats (1) + std::string ("\xff\xff\xff\x7f", 4), "list 'l'");
  refused ("ascii_word", "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n1 2 3\n4 five 6\n",
           "'five' is not a number");
  // More data than the header declares (a property line missing, a count too small): the records
  // would be misread unless the leftover is noticed.
  refused ("property_missing_binary", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
           "property float y\nproperty float z\nend_header\n" + floats (2) + floats (1), "12 bytes after the last element");
  refused ("property_missing_ascii", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
           "property float z\nend_header\n1 2 3 4\n5 6 7 8\n", "more values after the last element");
  refused ("empty_element", "ply\nformat ascii 1.0\nelement nothing 2147483647\nelement vertex 1\n" + xyz +
           "end_header\n1 2 3\n", "instances without properties");
  refused ("trailing_bytes", "ply\nformat binary_little_endian 1.0\nelement vertex 1\n" + xyz + "end_header\n" +
           floats (1) + "ab", "2 bytes after the last element");
  refused ("uchar_range", "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar x\nproperty float y\n"
           "property float z\nend_header\n256 2 3\n", "does not fit property 'x'");
}

TEST (CloudIO, PlyColoursArePackedAsPclRgb)
{
  // uchar red green blue become PCL's "rgb" field (blue in the lowest byte), with alpha "rgba".
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  for (const bool alpha : {false, true})
  {
    const std::string path = tempPath ("colour.ply");
    write (path, "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "property uchar red\nproperty uchar green\n"
                 "property uchar blue\n" + (alpha ? "property uchar alpha\n" : "") + "end_header\n1 2 3 10 20 30" +
                 (alpha ? " 40" : "") + "\n");
    pcl::PolygonMesh mesh;
    const pcl_ext::numerics::Status s = pcl_ext::io::loadPolygonMesh (path, mesh);
    ASSERT_TRUE (s.ok) << s.message;
    const pcl::PCLPointField* rgb = nullptr;
    for (const auto& f : mesh.cloud.fields)
      if (f.name == (alpha ? "rgba" : "rgb"))
        rgb = &f;
    ASSERT_NE (rgb, nullptr);
    std::uint32_t packed = 0;
    std::memcpy (&packed, mesh.cloud.data.data () + rgb->offset, 4);
    EXPECT_EQ (packed, (alpha ? 40u : 255u) << 24 | 10u << 16 | 20u << 8 | 30u);
    std::remove (path.c_str ());
  }
}
