// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/vertex_attributes.h>

#include <pcl_ext/core/parallel.h>

#include <pcl_ext/geometry/point_index.h>

#include <pcl/common/io.h>
#include <pcl/PCLPointField.h>
#include <pcl/conversions.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace pcl_ext {

namespace {

constexpr double kPi = 3.14159265358979323846;

} // namespace

numerics::Status
addVertexAttributes (const AttributeSamples& samples, const VertexAttributeOptions& opt, pcl::PolygonMesh& mesh)
{
  using numerics::Status;
  if (opt.k < 1 || opt.k > 64)
    return Status::failure ("the attribute neighbours k must be in [1, 64]");
  const std::size_t nv = static_cast<std::size_t> (mesh.cloud.width) * mesh.cloud.height;
  if (nv == 0 || mesh.cloud.data.empty ())
    return Status::success ();
  if (samples.points.empty ())
    return Status::failure ("no samples to take the vertex attributes from");
  if ((!samples.rgb.empty () && samples.rgb.size () != samples.points.size ()) ||
      (!samples.intensity.empty () && samples.intensity.size () != samples.points.size ()))
    return Status::failure ("the samples' colours or intensities do not match their points");

  // The vertex positions (the other fields are copied as they are below): float x y z, as every
  // mesh of the library has (pcl::fromPCLPointCloud2 would leave other types at zero).
  for (const char* name : {"x", "y", "z"})
  {
    const int f = pcl::getFieldIndex (mesh.cloud, name);
    if (f < 0 || mesh.cloud.fields[f].datatype != pcl::PCLPointField::FLOAT32)
      return Status::failure (std::string ("the mesh cloud has no float32 '") + name + "' field");
  }
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  if (v.size () != nv)
    return Status::failure ("the mesh cloud has no x, y, z");

  const numerics::PointIndex tree (samples.points);

  const bool colours = opt.colours && !samples.rgb.empty ();
  const bool intensity = opt.intensity && !samples.intensity.empty ();
  const double cell = opt.cell > 0.0 ? opt.cell : 1.0;
  const int k = static_cast<int> (std::min<std::size_t> (static_cast<std::size_t> (opt.k), samples.points.size ()));
  std::vector<std::uint32_t> rgb (colours ? nv : 0);
  std::vector<float> inten (intensity ? nv : 0), distance (opt.confidence ? nv : 0), density (opt.confidence ? nv : 0);
  numerics::detail::parallelFor (static_cast<long> (nv), [&] (long i) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    tree.knn (v[i].getVector3fMap ().cast<double> (), k, idx, d2);
    const int found = static_cast<int> (idx.size ());
    if (found <= 0)
      return;
    if (opt.confidence)
    {
      distance[i] = static_cast<float> (std::sqrt (static_cast<double> (d2[0])) / cell);
      const double r2 = std::max (static_cast<double> (d2[found - 1]), 1e-30);
      density[i] = static_cast<float> (found / (kPi * r2) * cell * cell);
    }
    if (!colours && !intensity)
      return;
    // Inverse squared distances; a sample on the vertex dominates (floor: a thousandth of a cell).
    const double floor2 = 1e-6 * cell * cell;
    double w_sum = 0.0, c[3] = {0.0, 0.0, 0.0}, s = 0.0;
    for (int j = 0; j < found; ++j)
    {
      const double w = 1.0 / (static_cast<double> (d2[j]) + floor2);
      w_sum += w;
      if (colours)
      {
        const std::uint32_t p = samples.rgb[static_cast<std::size_t> (idx[j])];
        c[0] += w * static_cast<double> ((p >> 16) & 0xffu);
        c[1] += w * static_cast<double> ((p >> 8) & 0xffu);
        c[2] += w * static_cast<double> (p & 0xffu);
      }
      if (intensity)
        s += w * static_cast<double> (samples.intensity[static_cast<std::size_t> (idx[j])]);
    }
    if (colours)
    {
      std::uint32_t out = 0;
      for (int ch = 0; ch < 3; ++ch)
        out = (out << 8) | static_cast<std::uint32_t> (std::clamp (std::lround (c[ch] / w_sum), 0L, 255L));
      rgb[i] = out;
    }
    if (intensity)
      inten[i] = static_cast<float> (s / w_sum);
  });

  // The new cloud: the fields the mesh had (but PCL's padding and those written now), then rgb,
  // intensity, sample_distance, sample_density (FLOAT32).
  std::vector<std::string> added;
  if (colours)
    added.push_back ("rgb");
  if (intensity)
    added.push_back ("intensity");
  if (opt.confidence)
    added.insert (added.end (), {kSampleDistanceField, kSampleDensityField});
  pcl::PCLPointCloud2 cloud;
  cloud.header = mesh.cloud.header;
  std::vector<const pcl::PCLPointField*> kept;
  std::uint32_t step = 0;
  for (const auto& f : mesh.cloud.fields)
  {
    const std::uint32_t size = static_cast<std::uint32_t> (pcl::getFieldSize (f.datatype)) * std::max<std::uint32_t> (f.count, 1);
    if (f.name == "_" || size == 0 || f.offset + size > mesh.cloud.point_step ||
        std::find (added.begin (), added.end (), f.name) != added.end () || (colours && f.name == "rgba"))
      continue;
    kept.push_back (&f);
    pcl::PCLPointField g = f;
    g.offset = step;
    step += size;
    cloud.fields.push_back (g);
  }
  for (const std::string& name : added)
  {
    pcl::PCLPointField field;
    field.name = name;
    field.offset = step;
    field.datatype = pcl::PCLPointField::FLOAT32;
    field.count = 1;
    cloud.fields.push_back (field);
    step += 4;
  }
  if (static_cast<std::uint64_t> (step) * nv > 0xffffffffu)
    return Status::failure ("the mesh with its attributes would exceed PCL's 32-bit row size");
  cloud.width = static_cast<std::uint32_t> (nv);
  cloud.height = 1;
  cloud.point_step = step;
  cloud.row_step = step * cloud.width;
  cloud.is_dense = mesh.cloud.is_dense;
  cloud.data.resize (static_cast<std::size_t> (cloud.row_step));
  const std::size_t in_width = mesh.cloud.width;
  for (std::size_t i = 0; i < nv; ++i)
  {
    const std::uint8_t* src = mesh.cloud.data.data () + (i / in_width) * mesh.cloud.row_step +
                              (i % in_width) * mesh.cloud.point_step;
    std::uint8_t* rec = cloud.data.data () + i * step;
    std::size_t f = 0;
    for (const pcl::PCLPointField* k : kept)
    {
      std::memcpy (rec + cloud.fields[f].offset, src + k->offset,
                   pcl::getFieldSize (k->datatype) * std::max<std::uint32_t> (k->count, 1));
      ++f;
    }
    const auto put = [&] (const void* value) { std::memcpy (rec + cloud.fields[f++].offset, value, 4); };
    if (colours)
      put (&rgb[i]); // the bits of PCL's packed float rgb
    if (intensity)
      put (&inten[i]);
    if (opt.confidence)
    {
      put (&distance[i]);
      put (&density[i]);
    }
  }
  mesh.cloud = std::move (cloud);
  return Status::success ();
}

void
appendSamples (const AttributeSamples& from, AttributeSamples& to)
{
  if (from.points.empty ())
    return;
  if (to.points.empty ())
  {
    to = from;
    return;
  }
  const auto append = [] (const auto& a, auto& b) {
    if (a.empty () || b.empty ())
      b.clear ();
    else
      b.insert (b.end (), a.begin (), a.end ());
  };
  append (from.rgb, to.rgb);
  append (from.intensity, to.intensity);
  to.points.insert (to.points.end (), from.points.begin (), from.points.end ());
}

} // namespace pcl_ext
