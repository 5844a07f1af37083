// SPDX-License-Identifier: BSD-3-Clause
// Point-cloud reading shared by pcd_to_mesh and mesh_viewer (moved out of pcd_to_mesh.cpp).

#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>
#include <pcl_ext/io/pcl_verbosity.h>

#include "io/format_checks.h"
#include "io/point_fields.h"
#include "io/point_readers.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <limits>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace fs = std::filesystem;

namespace pcl_ext {
namespace io {

namespace {

/** Every problem with the input file, as one line (turned into the Status of loadCloud). */
struct InputError : std::runtime_error
{
  explicit InputError (const std::string& what) : std::runtime_error (what) {}
};

bool validNormal (float nx, float ny, float nz)
{
  return std::isfinite (nx) && std::isfinite (ny) && std::isfinite (nz) && (nx * nx + ny * ny + nz * nz) > 1e-20f;
}

/** Parse "x y z" or "x y z nx ny nz" lines ('#' comments and blank lines skipped, ',' allowed as a
  * separator; "nan" is accepted and treated as a missing value later). Values stay double. */
void readXYZ (const std::string& path, std::vector<double>& xyz, std::vector<float>& normals, bool& has_normals)
{
  std::ifstream in (path);
  if (!in)
    throw InputError ("cannot read input '" + path + "'");
  std::string line;
  std::size_t line_number = 0;
  int columns = 0;
  std::vector<double> values;
  while (std::getline (in, line))
  {
    ++line_number;
    const std::size_t hash = line.find ('#');
    if (hash != std::string::npos)
      line.erase (hash);
    std::replace (line.begin (), line.end (), ',', ' ');
    std::istringstream ls (line);
    values.clear ();
    std::string token;
    while (ls >> token)
    {
      char* end = nullptr;
      const double v = std::strtod (token.c_str (), &end);
      if (end != token.c_str () + token.size ())
        throw InputError ("input '" + path + "' line " + std::to_string (line_number) + ": '" + token + "' is not a number");
      values.push_back (v);
    }
    if (values.empty ())
      continue;
    const int n = static_cast<int> (values.size ());
    if (n != 3 && n != 6)
      throw InputError ("input '" + path + "' line " + std::to_string (line_number) + ": expected 3 or 6 values, got " + std::to_string (n));
    if (columns == 0)
      columns = n;
    else if (n != columns)
      throw InputError ("input '" + path + "' line " + std::to_string (line_number) + ": " + std::to_string (n) +
                     " values where earlier lines have " + std::to_string (columns));
    xyz.insert (xyz.end (), values.begin (), values.begin () + 3);
    for (int k = 3; k < 6; ++k)
      normals.push_back (n == 6 ? static_cast<float> (values[k]) : 0.0f);
  }
  if (in.bad ())
    throw InputError ("error while reading input '" + path + "'");
  has_normals = columns == 6;
}

/** Copy field \a f of every point of \a blob into out[3 i + component] as double. */
void extractField (const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& f, const std::string& path,
                   int component, std::vector<double>& out)
{
  const std::string problem = detail::extractField (blob, f, component, out);
  if (!problem.empty ())
    throw InputError ("input '" + path + "': " + problem);
}

LoadedCloud loadCloudOrThrow (const std::string& path, bool use_normals)
{
  std::error_code ec;
  if (!fs::exists (path, ec))
    throw InputError ("input '" + path + "' does not exist");
  if (!fs::is_regular_file (path, ec))
    throw InputError ("input '" + path + "' is not a regular file");
  if (fs::file_size (path, ec) == 0)
    throw InputError ("input '" + path + "' is empty");

  const std::string ext = lowerExtension (path);
  std::vector<double> xyz;    // 3 per point, file coordinates
  std::vector<float> normals; // 3 per point (0 when the file has none)
  bool has_normals = false;
  bool float32_coordinates = false;
  LoadedCloud out;
  if (ext == ".pcd" || ext == ".ply")
  {
    // The headers are parsed and checked against the file, then the bodies read here: PCL's
    // readers trust the header and crash on crafted files (see io/point_readers.h).
    pcl::PCLPointCloud2 blob;
    std::string problem;
    if (ext == ".pcd")
    {
      detail::PcdLayout layout;
      problem = detail::checkPcdFile (path, layout);
      if (problem.empty ())
        problem = detail::readPcdBody (path, layout, blob);
    }
    else
    {
      detail::PlyLayout layout;
      problem = detail::checkPlyFile (path, layout);
      if (problem.empty ())
        problem = detail::readPlyBody (path, layout, blob, nullptr);
    }
    if (!problem.empty ())
      throw InputError ("input '" + path + "' is not a valid " + ext.substr (1) + " file: " + problem);
    // Fields by name, whatever their type (PCL's own conversion only copies a field whose type
    // matches the point type's, so double or integer coordinates would all read as zero).
    const char* const coordinate_names[3] = {"x", "y", "z"};
    const char* const normal_names[3] = {"normal_x", "normal_y", "normal_z"};
    const pcl::PCLPointField* coordinate[3] = {nullptr, nullptr, nullptr};
    const pcl::PCLPointField* normal[3] = {nullptr, nullptr, nullptr};
    const pcl::PCLPointField* colour = nullptr;
    const pcl::PCLPointField* intensity = nullptr;
    for (const auto& f : blob.fields)
    {
      bool used = false;
      if ((f.name == "rgb" || f.name == "rgba") && f.count == 1 && detail::typeSize (f.datatype) == 4 && !colour)
        colour = &f, used = true;
      if (f.name == "intensity" && f.count == 1 && !intensity)
        intensity = &f, used = true;
      for (int k = 0; k < 3; ++k)
      {
        if (f.name == coordinate_names[k] && !coordinate[k])
          coordinate[k] = &f, used = true;
        if (f.name == normal_names[k] && !normal[k])
          normal[k] = &f, used = true;
      }
      if (!used && f.name != "_") // "_": PCL's padding
        out.ignored_fields += (out.ignored_fields.empty () ? "" : " ") + f.name;
    }
    if (!coordinate[0] || !coordinate[1] || !coordinate[2])
      throw InputError ("input '" + path + "' has no x, y, z fields");
    float32_coordinates = coordinate[0]->datatype == pcl::PCLPointField::FLOAT32 ||
                          coordinate[1]->datatype == pcl::PCLPointField::FLOAT32 ||
                          coordinate[2]->datatype == pcl::PCLPointField::FLOAT32;
    has_normals = normal[0] && normal[1] && normal[2];
    const std::size_t n = static_cast<std::size_t> (blob.width) * blob.height;
    xyz.assign (3 * n, 0.0);
    for (int k = 0; k < 3; ++k)
      extractField (blob, *coordinate[k], path, k, xyz);
    if (colour)
    {
      // The bits of PCL's packed rgb (FLOAT32 or UINT32 alike: blue in the lowest byte).
      if (static_cast<std::size_t> (colour->offset) + 4 > blob.point_step ||
          blob.data.size () < static_cast<std::size_t> (blob.row_step) * blob.height)
        throw InputError ("input '" + path + "': field 'rgb' lies outside the point record");
      out.rgb.resize (n);
      for (std::size_t r = 0, i = 0; r < blob.height; ++r)
        for (std::size_t c = 0; c < blob.width; ++c, ++i)
        {
          std::uint32_t packed;
          std::memcpy (&packed, blob.data.data () + r * blob.row_step + c * blob.point_step + colour->offset, 4);
          out.rgb[i] = packed & 0x00ffffffu;
        }
    }
    if (intensity)
    {
      std::vector<double> v (3 * n, 0.0);
      extractField (blob, *intensity, path, 0, v);
      out.intensity.resize (n);
      for (std::size_t i = 0; i < n; ++i)
        out.intensity[i] = static_cast<float> (v[3 * i]);
    }
    normals.assign (3 * n, 0.0f);
    if (has_normals)
    {
      std::vector<double> nd (3 * n, 0.0);
      for (int k = 0; k < 3; ++k)
        extractField (blob, *normal[k], path, k, nd);
      for (std::size_t i = 0; i < nd.size (); ++i)
        normals[i] = static_cast<float> (nd[i]);
    }
  }
  else if (ext == ".xyz" || ext == ".txt")
    readXYZ (path, xyz, normals, has_normals);
  else
    throw InputError ("unknown input extension '" + ext + "' of '" + path + "' (use .pcd, .ply, .xyz or .txt)");

  const std::size_t n = xyz.size () / 3;
  out.points = n;
  out.normal_fields = has_normals;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
  Eigen::Vector3d hi = -lo;
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector3d q (xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (!q.allFinite ())
      continue;
    ++out.finite_points;
    lo = lo.cwiseMin (q);
    hi = hi.cwiseMax (q);
    largest = std::max (largest, q.cwiseAbs ().maxCoeff ());
    if (has_normals && validNormal (normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]))
      ++out.valid_normals;
  }
  if (out.points == 0)
    throw InputError ("input '" + path + "' contains no points");
  if (out.finite_points == 0)
    throw InputError ("input '" + path + "' contains no finite points");

  // Float32 coordinates far from the origin: the file itself has lost the detail (a LiDAR tile at
  // 6e5 m stored as float32 is quantised to 1/16 m); nothing can restore it, but the user is told.
  if (float32_coordinates)
  {
    const double extent = (hi - lo).maxCoeff ();
    const double step = numerics::floatStepAt (largest);
    if (extent > 0.0 && step > numerics::kPrecisionWarningFraction * extent)
    {
      std::ostringstream o;
      o.precision (3);
      o << "the file's float32 coordinates reach " << largest << " while the cloud spans " << extent
        << ": they are only " << step << " apart there (" << step / extent
        << " of the extent), so detail finer than that was lost when the file was written";
      out.warnings.push_back (o.str ());
    }
  }

  // Shift (in double) when float coordinates would be too coarse for the object: a float has 24
  // bits, so at |x| > 8 diagonals its step exceeds 1e-6 of the diagonal. The median, not the box
  // centre, so that a few strays far away do not move the origin off the object.
  const double diagonal = (hi - lo).norm ();
  if (largest > 8.0 * diagonal && largest > 0.0)
  {
    std::vector<double> axis;
    axis.reserve (out.finite_points);
    for (int k = 0; k < 3; ++k)
    {
      axis.clear ();
      for (std::size_t i = 0; i < n; ++i)
        if (std::isfinite (xyz[3 * i]) && std::isfinite (xyz[3 * i + 1]) && std::isfinite (xyz[3 * i + 2]))
          axis.push_back (xyz[3 * i + static_cast<std::size_t> (k)]);
      std::nth_element (axis.begin (), axis.begin () + static_cast<std::ptrdiff_t> (axis.size () / 2), axis.end ());
      out.origin[k] = axis[axis.size () / 2];
    }
  }

  pcl::PointCloud<pcl::PointNormal> cloud;
  cloud.resize (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    pcl::PointNormal& q = cloud[i];
    q.x = static_cast<float> (xyz[3 * i] - out.origin[0]);
    q.y = static_cast<float> (xyz[3 * i + 1] - out.origin[1]);
    q.z = static_cast<float> (xyz[3 * i + 2] - out.origin[2]);
    q.normal_x = normals[3 * i];
    q.normal_y = normals[3 * i + 1];
    q.normal_z = normals[3 * i + 2];
    q.curvature = 0.0f;
  }
  cloud.width = static_cast<std::uint32_t> (n);
  cloud.height = 1;
  cloud.is_dense = out.finite_points == n;

  if (use_normals && out.valid_normals > 0)
    out.with_normals.reset (new pcl::PointCloud<pcl::PointNormal> (std::move (cloud)));
  else
  {
    out.xyz.reset (new pcl::PointCloud<pcl::PointXYZ>);
    pcl::copyPointCloud (cloud, *out.xyz);
  }
  return out;
}

bool writeXYZ (const std::string& path, const numerics::SampledCloud& samples, bool with_normals)
{
  std::FILE* file = std::fopen (path.c_str (), "w");
  if (!file)
    return false;
  bool ok = true;
  for (std::size_t i = 0; i < samples.points.size () && ok; ++i)
  {
    const Eigen::Vector3f& p = samples.points[i];
    if (with_normals)
    {
      const Eigen::Vector3f& n = samples.normals[i];
      ok = std::fprintf (file, "%.9g %.9g %.9g %.9g %.9g %.9g\n", p.x (), p.y (), p.z (), n.x (),
                         n.y (), n.z ()) > 0;
    }
    else
      ok = std::fprintf (file, "%.9g %.9g %.9g\n", p.x (), p.y (), p.z ()) > 0;
  }
  ok = (std::fclose (file) == 0) && ok;
  return ok;
}

} // namespace

numerics::Status loadCloud (const std::string& path, bool use_normals, LoadedCloud& out)
{
  out = LoadedCloud ();
  try
  {
    out = loadCloudOrThrow (path, use_normals);
  }
  catch (const InputError& e)
  {
    return numerics::Status::failure (e.what ());
  }
  catch (const std::bad_alloc&)
  {
    out = LoadedCloud ();
    return numerics::Status::failure ("input '" + path + "' is too large for the memory available");
  }
  catch (const std::exception& e)
  {
    out = LoadedCloud ();
    return numerics::Status::failure ("cannot read input '" + path + "': " + e.what ());
  }
  return numerics::Status::success ();
}

void toPointCloud (const numerics::SampledCloud& samples, pcl::PointCloud<pcl::PointNormal>& cloud)
{
  cloud.clear ();
  cloud.reserve (samples.points.size ());
  for (std::size_t i = 0; i < samples.points.size (); ++i)
  {
    pcl::PointNormal p;
    p.getVector3fMap () = samples.points[i];
    p.getNormalVector3fMap () = samples.normals[i];
    p.curvature = 0.0f;
    cloud.push_back (p);
  }
  cloud.width = static_cast<std::uint32_t> (cloud.size ());
  cloud.height = 1;
  cloud.is_dense = true;
}

void toPointCloud (const numerics::SampledCloud& samples, pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  cloud.clear ();
  cloud.reserve (samples.points.size ());
  for (const auto& q : samples.points)
    cloud.push_back (pcl::PointXYZ (q.x (), q.y (), q.z ()));
  cloud.width = static_cast<std::uint32_t> (cloud.size ());
  cloud.height = 1;
  cloud.is_dense = true;
}

namespace {

/** The PCD/PLY/text writer for \a ext onto \a path; false on any failure (PCL's PCD writer
  * throws pcl::IOException on some, returns -1 on others). */
bool writeSamples (const std::string& path, const std::string& ext, const numerics::SampledCloud& samples,
                   bool with_normals)
{
  try
  {
    const ScopedPclVerbosity quiet;
    if (ext == ".xyz" || ext == ".txt")
      return writeXYZ (path, samples, with_normals);
    const auto write = [&] (const auto& cloud) {
      return (ext == ".pcd" ? pcl::io::savePCDFileBinary (path, cloud) : pcl::io::savePLYFileBinary (path, cloud)) == 0;
    };
    if (with_normals)
    {
      pcl::PointCloud<pcl::PointNormal> cloud;
      toPointCloud (samples, cloud);
      return write (cloud);
    }
    pcl::PointCloud<pcl::PointXYZ> cloud;
    toPointCloud (samples, cloud);
    return write (cloud);
  }
  catch (const std::exception&)
  {
    return false;
  }
}

} // namespace

numerics::Status saveSamples (const std::string& path, const numerics::SampledCloud& samples,
                              bool with_normals)
{
  const std::string ext = lowerExtension (path);
  if (ext != ".pcd" && ext != ".ply" && ext != ".xyz" && ext != ".txt")
    return numerics::Status::failure ("unknown output extension of '" + path + "' (use .pcd, .ply, .xyz or .txt)");
  AtomicOutput tmp (path);
  if (numerics::Status s = tmp.open (); !s.ok)
    return s;
  if (!writeSamples (tmp.writePath (), ext, samples, with_normals))
    return numerics::Status::failure ("cannot write '" + path + "'");
  return tmp.commit ();
}

} // namespace io
} // namespace pcl_ext
