// SPDX-License-Identifier: BSD-3-Clause
// PCD and PLY bodies read from the parsed header (see point_readers.h). The layouts: PCL's "The
// PCD (Point Cloud Data) file format" (binary: the point records one after the other;
// binary_compressed: two 32-bit little-endian sizes, then LZF data that expands to every field's
// values of all points, field after field) and Greg Turk's PLY description (elements in header
// order, each instance its properties in order; a list is its count, then the values).
#include "io/point_readers.h"
#include "io/point_fields.h"

#include <pcl/io/lzf.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace pcl_ext {
namespace io {
namespace detail {

namespace {

std::string str (std::uint64_t v) { return std::to_string (v); }

/** Sequential reads from a file through a buffer, with the bytes left known. */
class ByteReader
{
public:
  ByteReader (const std::string& path, std::uint64_t offset) : in_ (path, std::ios::binary)
  {
    in_.seekg (0, std::ios::end);
    const std::uint64_t size = in_ ? static_cast<std::uint64_t> (in_.tellg ()) : 0;
    left_ = size > offset ? size - offset : 0;
    in_.seekg (static_cast<std::streamoff> (offset));
  }
  bool ok () const { return static_cast<bool> (in_); }
  /** Bytes between the current position and the end of the file (as it was when opened). */
  std::uint64_t left () const { return left_ + (end_ - pos_); }

  bool read (void* dst, std::size_t n)
  {
    auto* out = static_cast<char*> (dst);
    while (n > 0)
    {
      if (pos_ == end_ && !fill ())
        return false;
      const std::size_t take = std::min (n, end_ - pos_);
      std::memcpy (out, buffer_.data () + pos_, take);
      pos_ += take, out += take, n -= take;
    }
    return true;
  }
  /** The next byte without consuming it; -1 at the end. */
  int peek ()
  {
    if (pos_ == end_ && !fill ())
      return -1;
    return static_cast<unsigned char> (buffer_[pos_]);
  }
  void skip () { ++pos_; }

private:
  bool fill ()
  {
    if (left_ == 0)
      return false;
    const std::size_t want = static_cast<std::size_t> (std::min<std::uint64_t> (left_, buffer_.size ()));
    in_.read (buffer_.data (), static_cast<std::streamsize> (want));
    const std::size_t got = static_cast<std::size_t> (in_.gcount ());
    if (got == 0)
    {
      left_ = 0; // the file shrank since it was opened
      return false;
    }
    left_ -= got;
    pos_ = 0;
    end_ = got;
    return true;
  }

  std::ifstream in_;
  std::vector<char> buffer_ = std::vector<char> (1 << 16);
  std::size_t pos_ = 0, end_ = 0;
  std::uint64_t left_ = 0;
};

/** \a token as a whole as double: from_chars, with one leading '+' allowed ("+-5" is not a number). */
bool parseNumber (const std::string& token, double& value)
{
  const bool plus = !token.empty () && token[0] == '+';
  if (plus && (token.size () == 1 || token[1] == '+' || token[1] == '-'))
    return false;
  const char* first = token.data () + (plus ? 1 : 0);
  const char* last = token.data () + token.size ();
  const auto r = std::from_chars (first, last, value);
  return r.ec == std::errc () && r.ptr == last;
}

bool isSpace (int c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

/** The next whitespace-separated token of an ascii body as double; false at the end or on a token
  * that is not a number (at most 64 characters; "nan" and "inf" accepted, a leading '+' too). */
bool nextNumber (ByteReader& in, double& value, std::string& token)
{
  int c;
  while ((c = in.peek ()) >= 0 && isSpace (c))
    in.skip ();
  token.clear ();
  while ((c = in.peek ()) >= 0 && !isSpace (c))
  {
    if (token.size () == 64)
      return false;
    token.push_back (static_cast<char> (c));
    in.skip ();
  }
  if (token.empty ())
    return false;
  return parseNumber (token, value);
}

/** PCL's datatype of a PCD field (TYPE, SIZE). */
std::uint8_t pcdDatatype (char type, std::uint64_t size)
{
  using F = pcl::PCLPointField;
  if (type == 'F')
    return size == 8 ? F::FLOAT64 : F::FLOAT32;
  const bool s = type == 'I';
  switch (size)
  {
    case 1: return s ? F::INT8 : F::UINT8;
    case 2: return s ? F::INT16 : F::UINT16;
    case 4: return s ? F::INT32 : F::UINT32;
    default: return s ? F::INT64 : F::UINT64;
  }
}

/** PCL's datatype of a PLY scalar type name (checked by checkPlyFile). */
std::uint8_t plyDatatype (const std::string& t)
{
  using F = pcl::PCLPointField;
  if (t == "char" || t == "int8") return F::INT8;
  if (t == "uchar" || t == "uint8") return F::UINT8;
  if (t == "short" || t == "int16") return F::INT16;
  if (t == "ushort" || t == "uint16") return F::UINT16;
  if (t == "int" || t == "int32") return F::INT32;
  if (t == "uint" || t == "uint32") return F::UINT32;
  if (t == "float" || t == "float32") return F::FLOAT32;
  return F::FLOAT64;
}

template <typename T>
bool storeAs (double v, std::uint8_t* p)
{
  if constexpr (std::is_floating_point_v<T>)
  {
    const T t = static_cast<T> (v);
    std::memcpy (p, &t, sizeof (T));
    return true;
  }
  else
  {
    // Integral: the value must be a whole number the type holds (2^63 is exact in double).
    if (!std::isfinite (v) || v != std::floor (v) ||
        v < static_cast<double> (std::numeric_limits<T>::lowest ()) ||
        v >= 2.0 * (static_cast<double> (std::numeric_limits<T>::max () / 2) + 1.0))
      return false;
    const T t = static_cast<T> (v);
    std::memcpy (p, &t, sizeof (T));
    return true;
  }
}

/** Write \a v at \a p as \a datatype; false when that type cannot hold it. */
bool storeValue (double v, std::uint8_t datatype, std::uint8_t* p)
{
  using F = pcl::PCLPointField;
  switch (datatype)
  {
    case F::INT8: return storeAs<std::int8_t> (v, p);
    case F::UINT8: return storeAs<std::uint8_t> (v, p);
    case F::INT16: return storeAs<std::int16_t> (v, p);
    case F::UINT16: return storeAs<std::uint16_t> (v, p);
    case F::INT32: return storeAs<std::int32_t> (v, p);
    case F::UINT32: return storeAs<std::uint32_t> (v, p);
    case F::INT64: return storeAs<std::int64_t> (v, p);
    case F::UINT64: return storeAs<std::uint64_t> (v, p);
    case F::FLOAT32: return storeAs<float> (v, p);
    case F::FLOAT64: return storeAs<double> (v, p);
    default: return false;
  }
}

void reverseBytes (std::uint8_t* p, std::size_t n) { std::reverse (p, p + n); }

constexpr bool kHostIsLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
// PCD bodies are little-endian and copied as they are; the PLY swap assumes the same host.
static_assert (kHostIsLittleEndian, "the PCD and PLY readers assume a little-endian host");

void initBlob (pcl::PCLPointCloud2& blob, std::uint64_t width, std::uint64_t height, std::uint64_t point_step)
{
  blob.width = static_cast<std::uint32_t> (width);
  blob.height = static_cast<std::uint32_t> (height);
  blob.point_step = static_cast<std::uint32_t> (point_step);
  blob.row_step = static_cast<std::uint32_t> (point_step * width);
  blob.is_bigendian = false;
  blob.is_dense = false;
  blob.data.assign (static_cast<std::size_t> (point_step * width * height), 0);
}

} // namespace

std::string
readPcdBody (const std::string& path, const PcdLayout& layout, pcl::PCLPointCloud2& blob)
{
  blob = pcl::PCLPointCloud2 ();
  std::uint64_t offset = 0;
  for (const PcdField& f : layout.fields)
  {
    pcl::PCLPointField pf;
    pf.name = f.name;
    pf.offset = static_cast<std::uint32_t> (offset);
    pf.datatype = pcdDatatype (f.type, f.size);
    pf.count = static_cast<std::uint32_t> (f.count);
    blob.fields.push_back (pf);
    offset += f.size * f.count;
  }
  // checkPcdFile checked the body's size against points x point_size before this allocation.
  initBlob (blob, layout.width, layout.height, layout.point_size);
  const std::uint64_t n = layout.points;
  ByteReader in (path, layout.data_offset);
  if (!in.ok ())
    return "cannot read its body";
  if (layout.data == "binary")
  {
    if (!in.read (blob.data.data (), blob.data.size ()))
      return "the binary body ends before its " + str (n) + " points";
    return "";
  }
  if (layout.data == "binary_compressed")
  {
    if (n == 0)
      return "";
    std::uint32_t sizes[2];
    if (!in.read (sizes, 8))
      return "the binary_compressed body has no size words";
    if (!kHostIsLittleEndian)
      for (auto& s : sizes)
        reverseBytes (reinterpret_cast<std::uint8_t*> (&s), 4);
    if (sizes[0] == 0 || sizes[0] > in.left () || sizes[1] != blob.data.size ())
      return "the binary_compressed size words do not match the header and the file";
    std::vector<char> compressed (sizes[0]);
    if (!in.read (compressed.data (), compressed.size ()))
      return "the compressed body ends early";
    std::vector<std::uint8_t> fields_first (blob.data.size ());
    // lzfDecompress checks every literal run and back reference against both buffers' ends.
    const unsigned int got = pcl::lzfDecompress (compressed.data (), sizes[0], fields_first.data (),
                                                 static_cast<unsigned int> (fields_first.size ()));
    if (got != fields_first.size ())
      return "the compressed body does not expand to " + str (fields_first.size ()) + " bytes";
    // Field after field -> point after point.
    std::size_t from = 0;
    for (std::size_t k = 0; k < layout.fields.size (); ++k)
    {
      const std::size_t bytes = static_cast<std::size_t> (layout.fields[k].size * layout.fields[k].count);
      for (std::uint64_t i = 0; i < n; ++i, from += bytes)
        std::memcpy (blob.data.data () + i * layout.point_size + blob.fields[k].offset, fields_first.data () + from, bytes);
    }
    return "";
  }
  // ascii: one point per non-blank line, COUNT values per field.
  std::uint64_t per_point = 0;
  for (const PcdField& f : layout.fields)
    per_point += f.count;
  std::ifstream text (path, std::ios::binary);
  text.seekg (static_cast<std::streamoff> (layout.data_offset));
  std::string line, token;
  std::uint64_t i = 0, line_number = 0;
  while (i < n && std::getline (text, line))
  {
    ++line_number;
    if (line.find_first_not_of (" \t\r") == std::string::npos)
      continue;
    std::istringstream ls (line);
    std::uint8_t* record = blob.data.data () + i * layout.point_size;
    std::uint64_t values = 0;
    for (std::size_t k = 0; k < layout.fields.size (); ++k)
    {
      const std::size_t size = static_cast<std::size_t> (layout.fields[k].size);
      for (std::uint64_t c = 0; c < layout.fields[k].count; ++c, ++values)
      {
        if (!(ls >> token))
          return "body line " + str (line_number) + " has " + str (values) + " values, the fields need " + str (per_point);
        double v = 0.0;
        if (!parseNumber (token, v))
          return "body line " + str (line_number) + ": '" + token.substr (0, 40) + "' is not a number";
        if (!storeValue (v, blob.fields[k].datatype, record + blob.fields[k].offset + c * size))
          return "body line " + str (line_number) + ": " + token.substr (0, 40) + " does not fit field '" +
                 layout.fields[k].name + "'";
      }
    }
    if (ls >> token)
      return "body line " + str (line_number) + " has more values than the fields' " + str (per_point);
    ++i;
  }
  if (i < n)
    return "the ascii body holds " + str (i) + " of its " + str (n) + " points";
  return "";
}

namespace {

/** Where a PLY vertex property goes in the blob. */
struct Slot
{
  bool skip = false;          ///< a list property of the vertex element
  int colour = -1;            ///< 0 red, 1 green, 2 blue, 3 alpha: a byte of the packed field
  std::uint32_t offset = 0;   ///< in the point record
  std::uint8_t datatype = 0;  ///< the blob's (and the file's) type
  std::size_t size = 0;       ///< bytes in the file
};

/** Reads one PLY scalar or list count of type \a type (binary or ascii) as double. */
class PlyValues
{
public:
  PlyValues (ByteReader& in, const std::string& format)
    : in_ (in), ascii_ (format == "ascii"), swap_ ((format == "binary_big_endian") == kHostIsLittleEndian)
  {
  }
  bool ascii () const { return ascii_; }
  std::uint64_t left () const { return in_.left (); }

  /** The raw bytes of a binary value in host order into \a p (size of \a datatype). */
  bool raw (std::uint8_t* p, std::size_t size)
  {
    if (!in_.read (p, size))
      return false;
    if (swap_ && size > 1)
      reverseBytes (p, size);
    return true;
  }
  bool value (std::uint8_t datatype, std::size_t size, double& v)
  {
    if (ascii_)
      return nextNumber (in_, v, token_);
    std::uint8_t b[8];
    if (!raw (b, size))
      return false;
    v = readValue (b, datatype);
    return true;
  }
  const std::string& token () const { return token_; }

private:
  ByteReader& in_;
  bool ascii_, swap_;
  std::string token_;
};

/** A list count: a whole number the rest of the file can hold (each value at least \a min_bytes). */
bool listCount (PlyValues& values, const std::string& count_type, std::size_t min_bytes, std::uint64_t& count)
{
  double c = 0.0;
  if (!values.value (plyDatatype (count_type), static_cast<std::size_t> (plyTypeSize (count_type)), c))
    return false;
  if (!std::isfinite (c) || c < 0.0 || c != std::floor (c) || c * static_cast<double> (min_bytes) > static_cast<double> (values.left ()))
    return false;
  count = static_cast<std::uint64_t> (c);
  return true;
}

} // namespace

std::string
readPlyBody (const std::string& path, const PlyLayout& layout, pcl::PCLPointCloud2& vertices,
             std::vector<pcl::Vertices>* polygons)
{
  vertices = pcl::PCLPointCloud2 ();
  if (polygons)
    polygons->clear ();
  const PlyElement* vertex = nullptr;
  for (const PlyElement& e : layout.elements)
    if (e.name == "vertex" && !vertex)
      vertex = &e;
  if (!vertex)
    return "no vertex element";

  // The vertex record: scalar properties in order, the colour bytes in one 4-byte field at the end.
  std::vector<Slot> slots (vertex->properties.size ());
  std::uint32_t offset = 0;
  int colour_of[4] = {-1, -1, -1, -1};
  const char* const colour_names[4] = {"red", "green", "blue", "alpha"};
  for (std::size_t k = 0; k < vertex->properties.size (); ++k)
    for (int c = 0; c < 4; ++c)
      if (vertex->properties[k].name == colour_names[c] && vertex->properties[k].count_type.empty () &&
          plyDatatype (vertex->properties[k].type) == pcl::PCLPointField::UINT8 && colour_of[c] < 0)
        colour_of[c] = static_cast<int> (k);
  const bool rgb = colour_of[0] >= 0 && colour_of[1] >= 0 && colour_of[2] >= 0;
  for (std::size_t k = 0; k < vertex->properties.size (); ++k)
  {
    const PlyProperty& p = vertex->properties[k];
    Slot& s = slots[k];
    s.size = static_cast<std::size_t> (plyTypeSize (p.type));
    s.datatype = plyDatatype (p.type);
    if (!p.count_type.empty ())
    {
      s.skip = true;
      continue;
    }
    for (int c = 0; c < 4 && rgb; ++c)
      if (colour_of[c] == static_cast<int> (k))
        s.colour = c;
    if (s.colour >= 0)
      continue;
    pcl::PCLPointField f;
    f.name = p.name == "nx" ? "normal_x" : p.name == "ny" ? "normal_y" : p.name == "nz" ? "normal_z" : p.name;
    f.offset = offset;
    f.datatype = s.datatype;
    f.count = 1;
    s.offset = offset;
    offset += static_cast<std::uint32_t> (s.size);
    vertices.fields.push_back (f);
  }
  if (rgb)
  {
    pcl::PCLPointField f;
    f.name = colour_of[3] >= 0 ? "rgba" : "rgb";
    f.offset = offset;
    f.datatype = colour_of[3] >= 0 ? pcl::PCLPointField::UINT32 : pcl::PCLPointField::FLOAT32;
    f.count = 1;
    for (Slot& s : slots)
      if (s.colour >= 0)
        s.offset = offset + static_cast<std::uint32_t> (s.colour == 3 ? 3 : 2 - s.colour); // b g r a
    offset += 4;
    vertices.fields.push_back (f);
  }
  // checkPlyFile checked that the body holds the declared elements' fixed-size parts.
  initBlob (vertices, vertex->count, 1, offset);
  if (rgb && colour_of[3] < 0)
    for (std::uint64_t i = 0; i < vertex->count; ++i)
      vertices.data[i * offset + offset - 1] = 255; // PCL's rgb: alpha byte 255

  const PlyElement* face = nullptr;
  for (const PlyElement& e : layout.elements)
    if (e.name == "face" && !face)
      face = &e;
  int face_list = -1;
  if (face && polygons)
    for (std::size_t k = 0; k < face->properties.size () && face_list < 0; ++k)
      if (!face->properties[k].count_type.empty () &&
          (face->properties[k].name == "vertex_indices" || face->properties[k].name == "vertex_index"))
        face_list = static_cast<int> (k);

  ByteReader in (path, layout.data_offset);
  if (!in.ok ())
    return "cannot read its body";
  PlyValues values (in, layout.format);
  const auto fail = [&] (const PlyElement& e, std::uint64_t i, const std::string& what) {
    return e.name + " " + str (i) + ": " + what;
  };
  for (const PlyElement& e : layout.elements)
  {
    const bool is_vertex = &e == vertex;
    const bool is_face = &e == face && face_list >= 0;
    if (is_face)
      polygons->reserve (static_cast<std::size_t> (e.count));
    for (std::uint64_t i = 0; i < e.count; ++i)
    {
      std::uint8_t* record = is_vertex ? vertices.data.data () + i * offset : nullptr;
      for (std::size_t k = 0; k < e.properties.size (); ++k)
      {
        const PlyProperty& p = e.properties[k];
        const std::size_t size = static_cast<std::size_t> (plyTypeSize (p.type));
        const std::uint8_t datatype = plyDatatype (p.type);
        if (!p.count_type.empty ())
        {
          std::uint64_t count = 0;
          if (!listCount (values, p.count_type, values.ascii () ? 2 : size, count))
            return fail (e, i, "list '" + p.name + "' has no valid count or more values than the file holds");
          const bool keep = is_face && static_cast<int> (k) == face_list;
          pcl::Vertices poly;
          if (keep)
            poly.vertices.reserve (static_cast<std::size_t> (count));
          for (std::uint64_t j = 0; j < count; ++j)
          {
            double v = 0.0;
            if (!values.value (datatype, size, v))
              return fail (e, i, "list '" + p.name + "' ends early or holds something that is not a number");
            if (keep)
            {
              if (!(v >= 0.0 && v < static_cast<double> (vertex->count) && v == std::floor (v)))
                return fail (e, i, "vertex index " + (values.ascii () ? values.token ().substr (0, 40) : std::to_string (v)) +
                                       " is not one of the " + str (vertex->count) + " vertices");
              poly.vertices.push_back (static_cast<std::uint32_t> (v));
            }
          }
          if (keep)
            polygons->push_back (std::move (poly));
          continue;
        }
        if (is_vertex && !values.ascii ())
        {
          const Slot& s = slots[k];
          std::uint8_t b[8];
          if (!values.raw (b, size))
            return fail (e, i, "the body ends early");
          std::memcpy (record + s.offset, b, s.colour >= 0 ? 1 : size);
          continue;
        }
        double v = 0.0;
        if (!values.value (datatype, size, v))
          return fail (e, i, values.ascii () ? "'" + values.token ().substr (0, 40) + "' is not a number or the body ends early"
                                             : "the body ends early");
        if (is_vertex)
        {
          const Slot& s = slots[k];
          if (!storeValue (v, datatype, record + s.offset))
            return fail (e, i, values.token ().substr (0, 40) + " does not fit property '" + p.name + "' (" + p.type + ")");
        }
      }
    }
  }
  // Data after the last element: the header does not describe the body (a property line missing,
  // a wrong type), and what was read is not what was written. A line end is tolerated.
  if (values.ascii ())
  {
    double v = 0.0;
    std::string token;
    if (nextNumber (in, v, token) || !token.empty ())
      return "more values after the last element than the header declares ('" + token.substr (0, 40) + "')";
  }
  else
  {
    const std::uint64_t left = in.left ();
    bool line_end = left <= 2;
    for (std::uint64_t k = 0; k < left && line_end; ++k)
    {
      const int c = in.peek ();
      in.skip ();
      line_end = c == '\n' || c == '\r';
    }
    if (!line_end)
      return str (left) + " bytes after the last element: the header does not describe the body";
  }
  return "";
}

} // namespace detail
} // namespace io
} // namespace pcl_ext
