// SPDX-License-Identifier: BSD-3-Clause
// Fields of a pcl::PCLPointCloud2 read by name whatever their type (private to pcl_ext_io): PCL's
// own conversion copies a field only when its type matches the point type's, so double or integer
// coordinates would read as zeros.
#pragma once

#include <pcl/PCLPointCloud2.h>
#include <pcl/PCLPointField.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace pcl_ext {
namespace io {
namespace detail {

/** Size in bytes of a PCLPointField datatype, 0 if unknown. */
inline std::size_t typeSize (std::uint8_t datatype)
{
  switch (datatype)
  {
    case pcl::PCLPointField::BOOL: case pcl::PCLPointField::INT8: case pcl::PCLPointField::UINT8: return 1;
    case pcl::PCLPointField::INT16: case pcl::PCLPointField::UINT16: return 2;
    case pcl::PCLPointField::INT32: case pcl::PCLPointField::UINT32: case pcl::PCLPointField::FLOAT32: return 4;
    case pcl::PCLPointField::FLOAT64: case pcl::PCLPointField::INT64: case pcl::PCLPointField::UINT64: return 8;
    default: return 0;
  }
}

template <typename T>
inline double as (const std::uint8_t* p)
{
  T v;
  std::memcpy (&v, p, sizeof (T));
  return static_cast<double> (v);
}

/** The value at \a p of a field of type \a datatype, as double (the blob is in host byte order:
  * PCL's readers swap big-endian PLY). */
inline double readValue (const std::uint8_t* p, std::uint8_t datatype)
{
  switch (datatype)
  {
    case pcl::PCLPointField::INT8: return as<std::int8_t> (p);
    case pcl::PCLPointField::UINT8: return as<std::uint8_t> (p);
    case pcl::PCLPointField::INT16: return as<std::int16_t> (p);
    case pcl::PCLPointField::UINT16: return as<std::uint16_t> (p);
    case pcl::PCLPointField::INT32: return as<std::int32_t> (p);
    case pcl::PCLPointField::UINT32: return as<std::uint32_t> (p);
    case pcl::PCLPointField::FLOAT32: return as<float> (p);
    case pcl::PCLPointField::FLOAT64: return as<double> (p);
    case pcl::PCLPointField::INT64: return as<std::int64_t> (p);
    case pcl::PCLPointField::UINT64: return as<std::uint64_t> (p);
    case pcl::PCLPointField::BOOL: return as<std::uint8_t> (p);
    default: return std::numeric_limits<double>::quiet_NaN ();
  }
}

/** Copy field \a f of every point of \a blob into out[3 i + component] as double (\a out has
  * 3 entries per point). \return "" or what is wrong with the field ("field 'x' has an unknown
  * type (9)", ...). */
inline std::string
extractField (const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& f, int component, std::vector<double>& out)
{
  const std::size_t size = typeSize (f.datatype);
  if (size == 0)
    return "field '" + f.name + "' has an unknown type (" + std::to_string (static_cast<int> (f.datatype)) + ")";
  if (static_cast<std::size_t> (f.offset) + size > blob.point_step)
    return "field '" + f.name + "' lies outside the point record";
  const std::size_t width = blob.width, height = blob.height;
  if (height > 0 && (static_cast<std::size_t> (blob.row_step) < width * blob.point_step ||
                     blob.data.size () < static_cast<std::size_t> (blob.row_step) * height))
    return "the data is shorter than its header declares";
  for (std::size_t r = 0; r < height; ++r)
    for (std::size_t c = 0; c < width; ++c)
      out[3 * (r * width + c) + static_cast<std::size_t> (component)] =
        readValue (blob.data.data () + r * blob.row_step + c * blob.point_step + f.offset, f.datatype);
  return "";
}

} // namespace detail
} // namespace io
} // namespace pcl_ext
