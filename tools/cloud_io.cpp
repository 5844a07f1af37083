// SPDX-License-Identifier: BSD-3-Clause
// Point-cloud reading shared by pcd_to_mesh and mesh_viewer (moved out of pcd_to_mesh.cpp).

#include "cloud_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace pcl_ext {
namespace tools {

std::string lowerExtension (const std::string& path)
{
  std::string ext = fs::path (path).extension ().string ();
  std::transform (ext.begin (), ext.end (), ext.begin (),
                  [] (unsigned char c) { return static_cast<char> (std::tolower (c)); });
  return ext;
}

namespace {

bool validNormal (float nx, float ny, float nz)
{
  return std::isfinite (nx) && std::isfinite (ny) && std::isfinite (nz) && (nx * nx + ny * ny + nz * nz) > 1e-20f;
}

/** Parse "x y z" or "x y z nx ny nz" lines ('#' comments and blank lines skipped, ',' allowed as a
  * separator; "nan" is accepted and treated as a missing value later). */
void readXYZ (const std::string& path, pcl::PointCloud<pcl::PointNormal>& cloud, bool& has_normals)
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
    pcl::PointNormal q;
    q.x = static_cast<float> (values[0]);
    q.y = static_cast<float> (values[1]);
    q.z = static_cast<float> (values[2]);
    q.normal_x = n == 6 ? static_cast<float> (values[3]) : 0.0f;
    q.normal_y = n == 6 ? static_cast<float> (values[4]) : 0.0f;
    q.normal_z = n == 6 ? static_cast<float> (values[5]) : 0.0f;
    q.curvature = 0.0f;
    cloud.push_back (q);
  }
  if (in.bad ())
    throw InputError ("error while reading input '" + path + "'");
  has_normals = columns == 6;
}

bool hasField (const pcl::PCLPointCloud2& blob, const std::string& name)
{
  return std::any_of (blob.fields.begin (), blob.fields.end (),
                      [&name] (const pcl::PCLPointField& f) { return f.name == name; });
}

} // namespace

LoadedCloud loadCloud (const std::string& path, bool use_normals)
{
  std::error_code ec;
  if (!fs::exists (path, ec))
    throw InputError ("input '" + path + "' does not exist");
  if (!fs::is_regular_file (path, ec))
    throw InputError ("input '" + path + "' is not a regular file");
  if (fs::file_size (path, ec) == 0)
    throw InputError ("input '" + path + "' is empty");

  const std::string ext = lowerExtension (path);
  pcl::PointCloud<pcl::PointNormal> cloud;
  bool has_normals = false;
  if (ext == ".pcd" || ext == ".ply")
  {
    pcl::PCLPointCloud2 blob;
    int rc = -1;
    {
      // The readers print their own errors; we report one line instead.
      const pcl::console::VERBOSITY_LEVEL level = pcl::console::getVerbosityLevel ();
      pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
      if (ext == ".pcd")
      {
        // PCL 1.13's PCDReader::read dereferences a missing FIELDS/DATA line (segfault on a text
        // file that is not a PCD): its readHeader accepts such a file, so check the header first.
        pcl::PCDReader reader;
        Eigen::Vector4f origin;
        Eigen::Quaternionf orientation;
        int version = 0, data_type = 0;
        unsigned int data_index = 0;
        rc = reader.readHeader (path, blob, origin, orientation, version, data_type, data_index);
        if (rc >= 0 && (blob.fields.empty () || data_index == 0))
          rc = -1;
        if (rc >= 0)
          rc = reader.read (path, blob);
      }
      else
        rc = pcl::PLYReader ().read (path, blob);
      has_normals = hasField (blob, "normal_x") && hasField (blob, "normal_y") && hasField (blob, "normal_z");
      // fromPCLPointCloud2 warns about every field the file lacks (curvature, normals).
      if (rc >= 0 && hasField (blob, "x") && hasField (blob, "y") && hasField (blob, "z"))
        pcl::fromPCLPointCloud2 (blob, cloud);
      pcl::console::setVerbosityLevel (level);
    }
    if (rc < 0)
      throw InputError ("cannot read input '" + path + "' (not a valid " + ext.substr (1) + " file?)");
    if (!hasField (blob, "x") || !hasField (blob, "y") || !hasField (blob, "z"))
      throw InputError ("input '" + path + "' has no x, y, z fields");
    if (!has_normals)
      for (auto& q : cloud)
        q.normal_x = q.normal_y = q.normal_z = 0.0f;
  }
  else if (ext == ".xyz" || ext == ".txt")
    readXYZ (path, cloud, has_normals);
  else
    throw InputError ("unknown input extension '" + ext + "' of '" + path + "' (use .pcd, .ply, .xyz or .txt)");

  LoadedCloud out;
  out.points = cloud.size ();
  out.normal_fields = has_normals;
  for (const auto& q : cloud)
  {
    if (!std::isfinite (q.x) || !std::isfinite (q.y) || !std::isfinite (q.z))
      continue;
    ++out.finite_points;
    if (has_normals && validNormal (q.normal_x, q.normal_y, q.normal_z))
      ++out.valid_normals;
  }
  if (out.points == 0)
    throw InputError ("input '" + path + "' contains no points");
  if (out.finite_points == 0)
    throw InputError ("input '" + path + "' contains no finite points");

  if (use_normals && out.valid_normals > 0)
  {
    out.with_normals.reset (new pcl::PointCloud<pcl::PointNormal> (std::move (cloud)));
    out.with_normals->width = static_cast<std::uint32_t> (out.with_normals->size ());
    out.with_normals->height = 1;
  }
  else
  {
    out.xyz.reset (new pcl::PointCloud<pcl::PointXYZ>);
    pcl::copyPointCloud (cloud, *out.xyz);
  }
  return out;
}

} // namespace tools
} // namespace pcl_ext
