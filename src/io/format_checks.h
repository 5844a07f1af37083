// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file format_checks.h
  * \brief PCD and PLY headers checked against the file before PCL sees it (private to pcl_ext_io).
  *
  * PCL 1.13's readers trust the header: PCDReader::readHeader allocates POINTS x point size at
  * once (0xFFFFFFF0 points in a 120-byte file: 8.5 GB), readBodyBinary decompresses a
  * binary_compressed body of size 0 into a null buffer (SIGSEGV), and PLYReader allocates every
  * declared element (400 million vertices in a 100-byte file: 4.7 GB, 8 s, then "not a valid
  * file"). Everything the body's size follows from is checked here first, from the file's bytes.
  */

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ext {
namespace io {
namespace detail {

/** One entry of FIELDS with its SIZE, TYPE ('I', 'U' or 'F') and COUNT. */
struct PcdField
{
  std::string name;
  std::uint64_t size = 0;
  char type = 'F';
  std::uint64_t count = 1;
};

struct PcdLayout
{
  std::vector<PcdField> fields;  ///< in the order of the header (and of a binary point record)
  std::uint64_t width = 0, height = 1;
  std::uint64_t points = 0;      ///< WIDTH x HEIGHT (= POINTS)
  std::uint64_t point_size = 0;  ///< bytes per point: sum of SIZE x COUNT
  std::uint64_t data_offset = 0; ///< first byte after the DATA line
  std::string data;              ///< ascii, binary or binary_compressed
};

/** \brief Parse and check the header of the PCD file \a path against its size and body.
  * \return "" when PCL may read it, else the reason in a few words ("declares 4294967280 points
  * of 16 bytes but holds 48 bytes of data"). */
std::string checkPcdFile (const std::string& path, PcdLayout& layout);

/** One PLY property: a scalar (\a count_type empty) or a list (count of type \a count_type, then
  * that many values of \a type). Types are the header's names ("float", "uint8", ...). */
struct PlyProperty
{
  std::string name, type, count_type;
};

struct PlyElement
{
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyLayout
{
  std::string format;            ///< ascii, binary_little_endian or binary_big_endian
  std::vector<PlyElement> elements;
  std::uint64_t data_offset = 0; ///< first byte after the end_header line
};

/** Bytes of a PLY scalar type name, 0 if unknown. */
std::uint64_t plyTypeSize (const std::string& type);

/** \brief Parse and check the header of the PLY file \a path: known format and property types,
  * element counts below 2^31, and a body at least as large as the declared elements need (binary:
  * their fixed-size properties and list counts; ascii: two characters per value).
  * \return "" when PCL may read it, else the reason. */
std::string checkPlyFile (const std::string& path, PlyLayout& layout);

} // namespace detail
} // namespace io
} // namespace pcl_ext
