// SPDX-License-Identifier: BSD-3-Clause
// PCD and PLY header checks before PCL reads the file (see format_checks.h). The formats: PCL's
// "The PCD (Point Cloud Data) file format" documentation (header lines VERSION, FIELDS, SIZE,
// TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA; binary_compressed bodies start with the
// compressed and the uncompressed size as 32-bit little-endian integers) and Greg Turk's PLY
// description (format, element, property [list], comment, obj_info, end_header).
#include "io/format_checks.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

namespace pcl_ext {
namespace io {
namespace detail {

namespace {

constexpr std::size_t kMaxHeaderBytes = 1 << 20;   ///< a header is a few hundred bytes
constexpr std::uint64_t kMaxFields = 100000;        ///< FIELDS entries
constexpr std::uint64_t kMaxCount = 1 << 20;        ///< COUNT of one field
constexpr std::uint64_t kMaxPoints = std::numeric_limits<std::int32_t>::max (); ///< PCL multiplies WIDTH x HEIGHT in 32 bits
/// LZF encodes at most 264 bytes in a 3-byte back-reference: no body expands more than ~88 times.
constexpr std::uint64_t kMaxLzfExpansion = 100;

bool parseCount (const std::string& token, std::uint64_t max, std::uint64_t& value)
{
  if (token.empty () || token[0] == '-' || token[0] == '+')
    return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull (token.c_str (), &end, 10);
  if (errno != 0 || end != token.c_str () + token.size () || v > max)
    return false;
  value = v;
  return true;
}

std::vector<std::string> tokens (std::istringstream& line)
{
  std::vector<std::string> out;
  std::string t;
  while (line >> t)
    out.push_back (t);
  return out;
}

std::string str (std::uint64_t v) { return std::to_string (v); }

/** The header lines of a file, up to kMaxHeaderBytes, with the size of the whole file. */
struct HeaderLines
{
  std::ifstream in;
  std::uint64_t file_size = 0;
  std::uint64_t consumed = 0; ///< bytes of the lines read so far: the body's offset after the last
  explicit HeaderLines (const std::string& path) : in (path, std::ios::binary)
  {
    in.seekg (0, std::ios::end);
    file_size = in ? static_cast<std::uint64_t> (in.tellg ()) : 0;
    in.seekg (0, std::ios::beg);
  }
  /** Next line without its '\r'; "" when there is one, else why not (\a until names the line
    * that should have ended the header). */
  std::string next (std::string& line, const std::string& until)
  {
    if (!std::getline (in, line))
      return "no " + until + " line";
    consumed += line.size () + 1;
    if (consumed > kMaxHeaderBytes)
      return "no " + until + " line in the first " + str (kMaxHeaderBytes) + " bytes";
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    return "";
  }
};

} // namespace

std::string
checkPcdFile (const std::string& path, PcdLayout& layout)
{
  layout = PcdLayout ();
  HeaderLines header (path);
  if (!header.in)
    return "cannot open";
  std::ifstream& in = header.in;
  const std::uint64_t file_size = header.file_size;

  std::vector<std::string> fields;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<char> types;
  bool have_width = false, have_height = false, have_points = false;
  std::uint64_t width = 0, height = 1, points = 0;
  std::string line;
  while (layout.data.empty ())
  {
    if (const std::string problem = header.next (line, "DATA"); !problem.empty ())
      return problem;
    std::istringstream ls (line);
    std::string key;
    if (!(ls >> key) || key[0] == '#')
      continue;
    const std::vector<std::string> values = tokens (ls);
    if (key == "FIELDS" || key == "COLUMNS")
    {
      if (values.empty () || values.size () > kMaxFields)
        return "FIELDS lists " + str (values.size ()) + " names";
      fields = values;
    }
    else if (key == "SIZE")
    {
      sizes.clear ();
      for (const auto& v : values)
      {
        std::uint64_t s = 0;
        if (!parseCount (v, 8, s) || (s != 1 && s != 2 && s != 4 && s != 8))
          return "SIZE '" + v + "' is not 1, 2, 4 or 8";
        sizes.push_back (s);
      }
    }
    else if (key == "TYPE")
    {
      types.clear ();
      for (const auto& v : values)
      {
        if (v.size () != 1 || (v[0] != 'I' && v[0] != 'U' && v[0] != 'F'))
          return "TYPE '" + v + "' is not I, U or F";
        types.push_back (v[0]);
      }
    }
    else if (key == "COUNT")
    {
      counts.clear ();
      for (const auto& v : values)
      {
        std::uint64_t c = 0;
        if (!parseCount (v, kMaxCount, c) || c == 0)
          return "COUNT '" + v + "' is not an integer in [1, " + str (kMaxCount) + "]";
        counts.push_back (c);
      }
    }
    else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS")
    {
      std::uint64_t v = 0;
      if (values.size () != 1 || !parseCount (values[0], std::numeric_limits<std::uint32_t>::max (), v))
        return key + " '" + (values.empty () ? std::string () : values[0]) + "' is not an integer in [0, 2^32 - 1]";
      if (key == "WIDTH")
        width = v, have_width = true;
      else if (key == "HEIGHT")
        height = v, have_height = true;
      else
        points = v, have_points = true;
    }
    else if (key == "DATA")
    {
      if (values.size () != 1 || (values[0] != "ascii" && values[0] != "binary" && values[0] != "binary_compressed"))
        return "DATA '" + (values.empty () ? std::string () : values[0]) + "' is not ascii, binary or binary_compressed";
      layout.data = values[0];
    }
  }
  layout.data_offset = header.consumed;
  if (fields.empty ())
    return "no FIELDS line";
  if (sizes.size () != fields.size () || types.size () != fields.size ())
    return "FIELDS, SIZE and TYPE list " + str (fields.size ()) + ", " + str (sizes.size ()) + " and " +
           str (types.size ()) + " entries";
  if (counts.empty ())
    counts.assign (fields.size (), 1);
  if (counts.size () != fields.size ())
    return "COUNT lists " + str (counts.size ()) + " entries for " + str (fields.size ()) + " fields";
  for (std::size_t i = 0; i < fields.size (); ++i)
  {
    if (types[i] == 'F' && sizes[i] != 4 && sizes[i] != 8)
      return "field '" + fields[i] + "' is a float of " + str (sizes[i]) + " bytes";
    layout.point_size += sizes[i] * counts[i];
    layout.fields.push_back (PcdField{fields[i], sizes[i], types[i], counts[i]});
  }
  // PCL's point_step, offsets and row_step are 32-bit (FIELDS x COUNT x SIZE reaches 2^39 here).
  if (layout.point_size > std::numeric_limits<std::uint32_t>::max ())
    return "a point of " + str (layout.point_size) + " bytes (more than 2^32 - 1)";
  if (!have_width && !have_points)
    return "neither WIDTH nor POINTS";
  if (!have_width)
    width = points, height = have_height ? height : 1;
  const std::uint64_t declared = width * height; // both < 2^32: no overflow in 64 bits
  if (have_points && declared != points)
    return "WIDTH x HEIGHT = " + str (width) + " x " + str (height) + " but POINTS " + str (points);
  if (declared > kMaxPoints)
    return "declares " + str (declared) + " points, more than PCL can index";
  if (width * layout.point_size > std::numeric_limits<std::uint32_t>::max ())
    return "a row of " + str (width) + " points of " + str (layout.point_size) + " bytes (more than 2^32 - 1)";
  layout.points = declared;
  layout.width = width;
  layout.height = height;
  if (layout.data_offset > file_size)
    return "ends inside its header";
  const std::uint64_t body = file_size - layout.data_offset;
  const std::uint64_t bytes = layout.points * layout.point_size; // < 2^31 x 2^32: fits
  const std::string declares =
      "declares " + str (layout.points) + " points of " + str (layout.point_size) + " bytes";

  if (layout.data == "binary")
  {
    if (body < bytes)
      return declares + " (" + str (bytes) + ") but holds " + str (body) + " bytes of data";
    if (body - bytes >= layout.point_size && layout.point_size > 0)
      return declares + " (" + str (bytes) + ") but holds " + str (body) + " bytes of data: WIDTH x HEIGHT is "
             "smaller than the data";
    return "";
  }
  if (layout.data == "binary_compressed")
  {
    if (layout.points == 0)
      return "";
    if (body < 8)
      return "binary_compressed body shorter than its 8-byte size words";
    unsigned char words[8];
    in.clear ();
    in.seekg (static_cast<std::streamoff> (layout.data_offset));
    if (!in.read (reinterpret_cast<char*> (words), 8))
      return "cannot read the binary_compressed size words";
    const std::uint64_t compressed = words[0] | (words[1] << 8) | (words[2] << 16) | (std::uint64_t (words[3]) << 24);
    const std::uint64_t uncompressed = words[4] | (words[5] << 8) | (words[6] << 16) | (std::uint64_t (words[7]) << 24);
    if (compressed == 0)
      return declares + " but its compressed body has size 0";
    if (compressed > body - 8)
      return "compressed body of " + str (compressed) + " bytes in " + str (body - 8) + " bytes of data";
    if (uncompressed != bytes)
      return declares + " (" + str (bytes) + ") but its compressed body expands to " + str (uncompressed);
    if (uncompressed > kMaxLzfExpansion * compressed + 16)
      return "a compressed body of " + str (compressed) + " bytes cannot expand to " + str (uncompressed);
    return "";
  }
  // ascii: one non-blank line per point.
  in.clear ();
  in.seekg (static_cast<std::streamoff> (layout.data_offset));
  std::uint64_t lines = 0;
  while (std::getline (in, line))
  {
    if (line.find_first_not_of (" \t\r") == std::string::npos)
      continue;
    if (++lines > layout.points)
      return declares + " but holds more point lines: WIDTH x HEIGHT is smaller than the data";
  }
  if (lines < layout.points)
    return declares + " but holds " + str (lines) + " point lines";
  return "";
}

/** Bytes of a PLY scalar type, 0 if unknown. */
std::uint64_t plyTypeSize (const std::string& t)
{
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8")
    return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16")
    return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
    return 4;
  if (t == "double" || t == "float64")
    return 8;
  return 0;
}

std::string
checkPlyFile (const std::string& path, PlyLayout& layout)
{
  layout = PlyLayout ();
  HeaderLines header (path);
  if (!header.in)
    return "cannot open";
  struct Element
  {
    std::string name;
    std::uint64_t count = 0;
    std::uint64_t min_bytes = 0; ///< binary: fixed properties + list counts
    std::uint64_t values = 0;    ///< ascii: values per element at least (a list: its count)
  };
  std::vector<Element> elements;
  std::string format, line;
  bool first = true, ended = false;
  while (!ended)
  {
    if (const std::string problem = header.next (line, "end_header"); !problem.empty ())
      return problem;
    if (first)
    {
      if (line != "ply")
        return "the first line is not 'ply'";
      first = false;
      continue;
    }
    std::istringstream ls (line);
    std::string key;
    if (!(ls >> key) || key == "comment" || key == "obj_info")
      continue;
    const std::vector<std::string> values = tokens (ls);
    if (key == "format")
    {
      if (values.empty () ||
          (values[0] != "ascii" && values[0] != "binary_little_endian" && values[0] != "binary_big_endian"))
        return "format '" + (values.empty () ? std::string () : values[0]) + "' is not ascii or binary";
      format = values[0];
    }
    else if (key == "element")
    {
      Element e;
      if (values.size () != 2 || !parseCount (values[1], kMaxPoints, e.count))
        return "element '" + line.substr (std::min<std::size_t> (line.size (), 8)) + "' has no count in [0, 2^31 - 1]";
      e.name = values[0];
      elements.push_back (e);
      layout.elements.push_back (PlyElement{e.name, e.count, {}});
    }
    else if (key == "property")
    {
      if (elements.empty ())
        return "a property before any element";
      Element& e = elements.back ();
      if (values.size () == 4 && values[0] == "list")
      {
        const std::uint64_t count_size = plyTypeSize (values[1]);
        if (count_size == 0 || values[1] == "float" || values[1] == "double" || values[1] == "float32" ||
            values[1] == "float64" || plyTypeSize (values[2]) == 0)
          return "property list '" + values[1] + " " + values[2] + "' has an unknown or float count type";
        e.min_bytes += count_size;
        e.values += 1;
        layout.elements.back ().properties.push_back (PlyProperty{values[3], values[2], values[1]});
      }
      else if (values.size () == 2)
      {
        const std::uint64_t size = plyTypeSize (values[0]);
        if (size == 0)
          return "property type '" + values[0] + "' is unknown";
        e.min_bytes += size;
        e.values += 1;
        layout.elements.back ().properties.push_back (PlyProperty{values[1], values[0], ""});
      }
      else
        return "malformed property line '" + line + "'";
    }
    else if (key == "end_header")
      ended = true;
    else
      return "unknown header line '" + line.substr (0, 40) + "'";
  }
  if (format.empty ())
    return "no format line";
  layout.format = format;
  layout.data_offset = header.consumed;
  // An element without properties takes no bytes, so nothing bounds its count by the file
  // (2^31 - 1 instances of nothing: a loop of that length in the reader).
  for (const PlyElement& e : layout.elements)
    if (e.count > 0 && e.properties.empty ())
      return "element '" + e.name.substr (0, 40) + "' declares " + str (e.count) + " instances without properties";
  const std::uint64_t body = header.file_size >= header.consumed ? header.file_size - header.consumed : 0;
  std::uint64_t need = 0;
  for (const Element& e : elements)
  {
    const std::uint64_t per = format == "ascii" ? 2 * e.values : e.min_bytes;
    need += e.count * per; // < 2^31 x (2^20 properties x 8): fits
    if (need > body)
      return "declares " + str (e.count) + " " + e.name + " elements (with those before, at least " + str (need) +
             " bytes) but holds " + str (body) + " bytes of data";
  }
  return "";
}

} // namespace detail
} // namespace io
} // namespace pcl_ext
