// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/io/mesh_io.h>
#include <pcl_ext/io/pcl_verbosity.h>

#include "io/format_checks.h"
#include "io/point_readers.h"
#include "io/point_fields.h"

#include <pcl/conversions.h>
#include <pcl/io/obj_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/io/vtk_io.h>
#include <pcl/io/vtk_lib_io.h>
#include <pcl/point_types.h>

#include <vtkObject.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace pcl_ext {
namespace io {

using numerics::Status;

// ---------------------------------------------------------------------------------------------
namespace {

/** OUTPUT.tmp-<pid>, or DIR/.pcl_ext-<pid>.tmp when the name would exceed the file system's limit. */
std::string temporaryName (const std::string& final_path)
{
  const std::string pid = std::to_string (static_cast<long> (::getpid ()));
  const fs::path final_fs (final_path);
  const std::string suffix = ".tmp-" + pid;
  if (final_fs.filename ().string ().size () + suffix.size () <= 255)
    return final_path + suffix;
  return (final_fs.parent_path () / (".pcl_ext-" + pid + ".tmp")).string ();
}

std::string errnoText () { return std::strerror (errno); }

} // namespace

AtomicOutput::AtomicOutput (const std::string& final_path) : final_ (final_path), path_ (temporaryName (final_path)) {}

AtomicOutput::~AtomicOutput ()
{
  closeAll ();
  if (created_ && !committed_)
    ::unlink (path_.c_str ());
}

void
AtomicOutput::closeAll ()
{
  if (fd_ >= 0)
    ::close (fd_);
  if (staging_fd_ >= 0)
    ::close (staging_fd_);
  fd_ = staging_fd_ = -1;
}

Status
AtomicOutput::open ()
{
  const std::string failed = "cannot write output '" + final_ + "': ";
  std::error_code ec;
  if (fs::is_directory (final_, ec))
    return Status::failure (failed + "it is a directory");
  if (fd_ >= 0)
    return Status::success ();
  fd_ = ::open (path_.c_str (), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0)
    return Status::failure (failed + errnoText ());
  created_ = true;
  staging_fd_ = ::memfd_create ("pcl_ext-output", MFD_CLOEXEC);
  if (staging_fd_ < 0)
    return Status::failure (failed + "no in-memory staging file: " + errnoText ());
  staging_ = "/proc/self/fd/" + std::to_string (staging_fd_);
  return Status::success ();
}

Status
AtomicOutput::commit ()
{
  if (fd_ < 0 || staging_fd_ < 0)
    return Status::failure ("cannot write output '" + final_ + "': not opened");
  const auto fail = [this] (const std::string& why) {
    closeAll ();
    return Status::failure ("cannot write output '" + final_ + "': " + why);
  };
  // A file-size limit (ulimit -f) also cuts the in-memory file, and the writers do not notice:
  // a complete file is smaller than the limit, one that reached it was cut.
  struct stat st{};
  rlimit limit{};
  if (::fstat (staging_fd_, &st) != 0)
    return fail (errnoText ());
  if (::getrlimit (RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
      static_cast<rlim_t> (st.st_size) >= limit.rlim_cur)
    return fail (std::string (std::strerror (EFBIG)) + " (the file-size limit, ulimit -f)");
  if (::lseek (staging_fd_, 0, SEEK_SET) != 0)
    return fail (errnoText ());
  std::vector<char> buffer (1 << 20);
  for (;;)
  {
    const ssize_t got = ::read (staging_fd_, buffer.data (), buffer.size ());
    if (got < 0 && errno == EINTR)
      continue;
    if (got < 0)
      return fail (errnoText ());
    if (got == 0)
      break;
    for (ssize_t done = 0; done < got;)
    {
      const ssize_t put = ::write (fd_, buffer.data () + done, static_cast<std::size_t> (got - done));
      if (put < 0 && errno == EINTR)
        continue;
      if (put <= 0)
        return fail (put < 0 ? errnoText () : "write returned 0");
      done += put;
    }
  }
  if (::fsync (fd_) != 0)
    return fail (errnoText ());
  const int fd = fd_;
  fd_ = -1;
  if (::close (fd) != 0)
    return fail (errnoText ());
  ::close (staging_fd_);
  staging_fd_ = -1;
  if (std::rename (path_.c_str (), final_.c_str ()) != 0)
    return Status::failure ("cannot rename '" + path_ + "' to '" + final_ + "': " + errnoText ());
  committed_ = true;
  return Status::success ();
}

// ---------------------------------------------------------------------------------------------
namespace {

bool isCommentOrBlank (const std::string& line)
{
  for (const char c : line)
  {
    if (c == '#')
      return true;
    if (!std::isspace (static_cast<unsigned char> (c)))
      return false;
  }
  return true;
}

/** Next line that is neither blank nor a comment; false at end of file. */
bool nextDataLine (std::istream& in, std::string& line, std::size_t& line_number)
{
  while (std::getline (in, line))
  {
    ++line_number;
    if (!isCommentOrBlank (line))
      return true;
  }
  return false;
}

/** The fields of a mesh cloud a writer writes, in order: every single-valued field but PCL's
  * padding ("_"); x y z first. */
struct VertexLayout
{
  const pcl::PCLPointField* xyz[3] = {nullptr, nullptr, nullptr};
  std::vector<const pcl::PCLPointField*> others; ///< in the cloud's order
  bool ok = false;
};

VertexLayout vertexLayout (const pcl::PCLPointCloud2& cloud)
{
  VertexLayout l;
  const char* names[3] = {"x", "y", "z"};
  for (const auto& f : cloud.fields)
  {
    if (f.name == "_" || f.count != 1 || detail::typeSize (f.datatype) == 0 ||
        static_cast<std::size_t> (f.offset) + detail::typeSize (f.datatype) > cloud.point_step)
      continue;
    bool coordinate = false;
    for (int k = 0; k < 3; ++k)
      if (f.name == names[k] && !l.xyz[k])
        l.xyz[k] = &f, coordinate = true;
    if (!coordinate)
      l.others.push_back (&f);
  }
  const std::size_t n = static_cast<std::size_t> (cloud.width) * cloud.height;
  l.ok = l.xyz[0] && l.xyz[1] && l.xyz[2] && cloud.data.size () >= n * cloud.point_step;
  return l;
}

const char* plyTypeName (std::uint8_t datatype)
{
  switch (datatype)
  {
  case pcl::PCLPointField::INT8: return "char";
  case pcl::PCLPointField::UINT8: return "uchar";
  case pcl::PCLPointField::INT16: return "short";
  case pcl::PCLPointField::UINT16: return "ushort";
  case pcl::PCLPointField::INT32: return "int";
  case pcl::PCLPointField::UINT32: return "uint";
  case pcl::PCLPointField::FLOAT32: return "float";
  default: return "double"; // FLOAT64, and 64-bit integers and BOOL written converted (PLY has neither)
  }
}

/** Whether a field is written with its own bytes (PLY has the type), else converted to double. */
bool plyNative (std::uint8_t datatype) { return datatype <= pcl::PCLPointField::FLOAT64; }

/** The polygons are writable: each at most 255 corners (PLY's uchar count), every index a vertex. */
bool validPolygons (const pcl::PolygonMesh& mesh, std::size_t n)
{
  for (const auto& poly : mesh.polygons)
  {
    if (poly.vertices.size () > 255)
      return false;
    for (const auto idx : poly.vertices)
      if (static_cast<std::size_t> (idx) >= n)
        return false;
  }
  return true;
}

bool isColourField (const pcl::PCLPointField& f) { return (f.name == "rgb" || f.name == "rgba") && detail::typeSize (f.datatype) == 4; }

/** Binary little-endian PLY of every vertex field of \a mesh (vertex_attributes.h's colours,
  * intensity and confidence included): x y z as float, or as double shifted by a non-zero
  * \a origin (PCL's writer has float only); normal_x.. as nx ny nz; PCL's packed rgb / rgba as
  * uchar red green blue [alpha]; the other fields with their own type and name. */
bool savePLYMesh (const std::string& path, const pcl::PolygonMesh& mesh, const Eigen::Vector3d& origin)
{
  const VertexLayout l = vertexLayout (mesh.cloud);
  const std::size_t n = static_cast<std::size_t> (mesh.cloud.width) * mesh.cloud.height;
  if (!l.ok || !validPolygons (mesh, n))
    return false;
  // Double when shifted, or when the cloud has double coordinates (nothing rounded).
  const bool shifted = !origin.isZero ();
  const bool wide = shifted || l.xyz[0]->datatype == pcl::PCLPointField::FLOAT64 ||
                    l.xyz[1]->datatype == pcl::PCLPointField::FLOAT64 || l.xyz[2]->datatype == pcl::PCLPointField::FLOAT64;
  std::ofstream out (path, std::ios::binary | std::ios::trunc);
  if (!out)
    return false;
  out << "ply\nformat binary_little_endian 1.0\ncomment pcl_ext" << (wide ? ": double coordinates" : "") << "\n"
      << "element vertex " << n << "\n";
  for (const char* c : {"x", "y", "z"})
    out << "property " << (wide ? "double " : "float ") << c << "\n";
  for (const pcl::PCLPointField* f : l.others)
  {
    if (isColourField (*f))
      out << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
          << (f->name == "rgba" ? "property uchar alpha\n" : "");
    else
    {
      const std::string name = f->name == "normal_x" ? "nx" : f->name == "normal_y" ? "ny" : f->name == "normal_z" ? "nz" : f->name;
      out << "property " << plyTypeName (f->datatype) << " " << name << "\n";
    }
  }
  out << "element face " << mesh.polygons.size () << "\nproperty list uchar int vertex_indices\nend_header\n";
  static_assert (sizeof (double) == 8 && sizeof (std::int32_t) == 4, "PLY types");
  const std::uint16_t probe = 1;
  const bool little = *reinterpret_cast<const std::uint8_t*> (&probe) == 1;
  auto put = [&out, little] (const void* data, std::size_t size) {
    char buf[8];
    std::memcpy (buf, data, size);
    if (!little)
      std::reverse (buf, buf + size);
    out.write (buf, static_cast<std::streamsize> (size));
  };
  std::vector<char> record;
  for (std::size_t i = 0; i < n; ++i)
  {
    const std::uint8_t* rec = mesh.cloud.data.data () + i * mesh.cloud.point_step;
    for (int k = 0; k < 3; ++k)
    {
      const double c = detail::readValue (rec + l.xyz[k]->offset, l.xyz[k]->datatype);
      if (wide)
      {
        const double w = origin[k] + c;
        put (&w, 8);
      }
      else
      {
        const float w = static_cast<float> (c);
        put (&w, 4);
      }
    }
    for (const pcl::PCLPointField* f : l.others)
    {
      if (isColourField (*f))
      {
        std::uint32_t packed;
        std::memcpy (&packed, rec + f->offset, 4);
        const std::uint8_t rgba[4] = {static_cast<std::uint8_t> (packed >> 16), static_cast<std::uint8_t> (packed >> 8),
                                      static_cast<std::uint8_t> (packed), static_cast<std::uint8_t> (packed >> 24)};
        out.write (reinterpret_cast<const char*> (rgba), f->name == "rgba" ? 4 : 3);
      }
      else if (plyNative (f->datatype))
        put (rec + f->offset, detail::typeSize (f->datatype));
      else
      {
        const double w = detail::readValue (rec + f->offset, f->datatype);
        put (&w, 8);
      }
    }
  }
  for (const auto& poly : mesh.polygons)
  {
    const std::uint8_t count = static_cast<std::uint8_t> (poly.vertices.size ());
    out.write (reinterpret_cast<const char*> (&count), 1);
    for (const auto idx : poly.vertices)
    {
      const std::int32_t v = static_cast<std::int32_t> (idx);
      put (&v, 4);
    }
  }
  out.close ();
  return !out.fail ();
}

/** Legacy VTK polydata (ASCII) of every vertex field of \a mesh: POINTS in double (shifted by
  * \a origin), POLYGONS, then POINT_DATA: NORMALS from normal_x.., COLOR_SCALARS from PCL's
  * packed rgb / rgba, and one SCALARS array per other field (intensity, sample_distance, ...).
  * PCL's saveVTKFile writes the colours only, and float coordinates. */
bool saveVTKMesh (const std::string& path, const pcl::PolygonMesh& mesh, const Eigen::Vector3d& origin)
{
  const VertexLayout l = vertexLayout (mesh.cloud);
  const std::size_t n = static_cast<std::size_t> (mesh.cloud.width) * mesh.cloud.height;
  if (!l.ok || !validPolygons (mesh, n))
    return false;
  std::ofstream out (path, std::ios::trunc);
  if (!out)
    return false;
  out.precision (17);
  out << "# vtk DataFile Version 3.0\npcl_ext mesh\nASCII\nDATASET POLYDATA\nPOINTS " << n << " double\n";
  const auto value = [&mesh] (std::size_t i, const pcl::PCLPointField& f) {
    return detail::readValue (mesh.cloud.data.data () + i * mesh.cloud.point_step + f.offset, f.datatype);
  };
  for (std::size_t i = 0; i < n; ++i)
    out << origin.x () + value (i, *l.xyz[0]) << ' ' << origin.y () + value (i, *l.xyz[1]) << ' '
        << origin.z () + value (i, *l.xyz[2]) << '\n';
  std::size_t entries = 0;
  for (const auto& poly : mesh.polygons)
    entries += 1 + poly.vertices.size ();
  out << "POLYGONS " << mesh.polygons.size () << ' ' << entries << '\n';
  for (const auto& poly : mesh.polygons)
  {
    out << poly.vertices.size ();
    for (const auto idx : poly.vertices)
      out << ' ' << idx;
    out << '\n';
  }
  const pcl::PCLPointField* normal[3] = {nullptr, nullptr, nullptr};
  const pcl::PCLPointField* colour = nullptr;
  std::vector<const pcl::PCLPointField*> scalars;
  for (const pcl::PCLPointField* f : l.others)
  {
    if (f->name == "normal_x")
      normal[0] = f;
    else if (f->name == "normal_y")
      normal[1] = f;
    else if (f->name == "normal_z")
      normal[2] = f;
    else if (isColourField (*f))
      colour = f;
    else if (f->name != "curvature")
      scalars.push_back (f);
  }
  const bool normals = normal[0] && normal[1] && normal[2];
  if (normals || colour || !scalars.empty ())
    out << "POINT_DATA " << n << '\n';
  out.precision (9);
  if (normals)
  {
    out << "NORMALS Normals float\n";
    for (std::size_t i = 0; i < n; ++i)
      out << value (i, *normal[0]) << ' ' << value (i, *normal[1]) << ' ' << value (i, *normal[2]) << '\n';
  }
  if (colour)
  {
    const bool alpha = colour->name == "rgba";
    out << "COLOR_SCALARS RGB" << (alpha ? "A 4" : " 3") << '\n';
    out.precision (6);
    for (std::size_t i = 0; i < n; ++i)
    {
      std::uint32_t packed;
      std::memcpy (&packed, mesh.cloud.data.data () + i * mesh.cloud.point_step + colour->offset, 4);
      out << ((packed >> 16) & 0xffu) / 255.0 << ' ' << ((packed >> 8) & 0xffu) / 255.0 << ' ' << (packed & 0xffu) / 255.0;
      if (alpha)
        out << ' ' << (packed >> 24) / 255.0;
      out << '\n';
    }
    out.precision (9);
  }
  for (const pcl::PCLPointField* f : scalars)
  {
    out << "SCALARS " << f->name << (f->datatype == pcl::PCLPointField::FLOAT64 ? " double" : " float")
        << " 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < n; ++i)
      out << value (i, *f) << '\n';
  }
  out.close ();
  return !out.fail ();
}

/** Every polygon fan-triangulated into \a mesh; the vertices' x y z of whatever numeric type
  * (the double PLY writeMesh writes far from the origin comes back in double). */
Status toIndexedMesh (const pcl::PolygonMesh& pm, const std::string& path, numerics::IndexedMesh& mesh)
{
  const std::size_t n = static_cast<std::size_t> (pm.cloud.width) * pm.cloud.height;
  const char* const names[3] = {"x", "y", "z"};
  const pcl::PCLPointField* field[3] = {nullptr, nullptr, nullptr};
  for (int k = 0; k < 3; ++k)
  {
    for (const auto& f : pm.cloud.fields)
      if (f.name == names[k])
        field[k] = &f;
    if (!field[k])
      return Status::failure ("'" + path + "' has no vertex coordinate '" + names[k] + "'");
  }
  if (pm.cloud.data.size () < n * pm.cloud.point_step)
    return Status::failure ("'" + path + "': the vertex data is shorter than its header declares");
  std::vector<double> xyz (3 * n, 0.0);
  for (int k = 0; k < 3; ++k)
  {
    const std::string problem = detail::extractField (pm.cloud, *field[k], k, xyz);
    if (!problem.empty ())
      return Status::failure ("'" + path + "': " + problem);
  }
  mesh.vertices.reserve (n);
  for (std::size_t i = 0; i < n; ++i)
    mesh.vertices.emplace_back (xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  const int count = static_cast<int> (n);
  for (const auto& poly : pm.polygons)
  {
    const auto& v = poly.vertices;
    for (std::size_t k = 1; k + 1 < v.size (); ++k)
    {
      const Eigen::Vector3i t (static_cast<int> (v[0]), static_cast<int> (v[k]),
                               static_cast<int> (v[k + 1]));
      if ((t.array () < 0).any () || (t.array () >= count).any ())
        return Status::failure ("'" + path + "' has a vertex index out of range");
      mesh.triangles.push_back (t);
    }
  }
  return Status::success ();
}

void toPolygonMesh (const numerics::IndexedMesh& mesh, pcl::PolygonMesh& pm)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve (mesh.vertices.size ());
  for (const auto& v : mesh.vertices)
    cloud.push_back (pcl::PointXYZ (static_cast<float> (v.x ()), static_cast<float> (v.y ()),
                                    static_cast<float> (v.z ())));
  pcl::toPCLPointCloud2 (cloud, pm.cloud);
  pm.polygons.clear ();
  pm.polygons.reserve (mesh.triangles.size ());
  for (const auto& t : mesh.triangles)
  {
    pcl::Vertices f;
    f.vertices = {t[0], t[1], t[2]};
    pm.polygons.push_back (f);
  }
}

} // namespace

// ---------------------------------------------------------------------------------------------
std::string lowerExtension (const std::string& path)
{
  std::string ext = fs::path (path).extension ().string ();
  std::transform (ext.begin (), ext.end (), ext.begin (),
                  [] (unsigned char c) { return static_cast<char> (std::tolower (c)); });
  return ext;
}

numerics::Status readOFF (const std::string& path, numerics::IndexedMesh& mesh)
{
  mesh = numerics::IndexedMesh ();
  std::ifstream in (path);
  if (!in)
    return numerics::Status::failure ("cannot open '" + path + "'");
  std::string line;
  std::size_t line_number = 0;
  if (!nextDataLine (in, line, line_number))
    return numerics::Status::failure ("'" + path + "' is empty");
  // Header: "OFF" (or COFF/NOFF/...), the counts may follow on the same line.
  std::istringstream header (line);
  std::string keyword;
  header >> keyword;
  if (keyword.size () < 3 || keyword.compare (keyword.size () - 3, 3, "OFF") != 0)
    return numerics::Status::failure ("'" + path + "' is not an OFF file (header '" + keyword + "')");
  if (keyword.find ("BINARY") != std::string::npos || line.find ("BINARY") != std::string::npos)
    return numerics::Status::failure ("'" + path + "': binary OFF is not supported");
  long long nv = -1, nf = -1, ne = 0;
  if (!(header >> nv))
  {
    header.clear ();
    if (!nextDataLine (in, line, line_number))
      return numerics::Status::failure ("'" + path + "': missing vertex/face counts");
    header.str (line);
    header >> nv;
  }
  header >> nf >> ne;
  if (!header || nv <= 0 || nf <= 0)
    return numerics::Status::failure ("'" + path + "': bad vertex/face counts at line " + std::to_string (line_number));

  // A vertex line holds at least 6 characters ("0 0 0\n"), a face line 8: counts the file cannot
  // hold are refused before anything is allocated for them (fuzzing: 2^48 declared vertices).
  std::error_code size_error;
  const auto file_size = static_cast<long long> (fs::file_size (path, size_error));
  if (size_error || nv > file_size / 6 || nf > file_size / 8)
    return numerics::Status::failure ("'" + path + "': declares " + std::to_string (nv) + " vertices and " +
                                      std::to_string (nf) + " faces, more than its " + std::to_string (file_size) +
                                      " bytes can hold");
  mesh.vertices.reserve (static_cast<std::size_t> (nv));
  for (long long i = 0; i < nv; ++i)
  {
    if (!nextDataLine (in, line, line_number))
      return numerics::Status::failure ("'" + path + "': file ends after " + std::to_string (i) + " of " + std::to_string (nv) + " vertices");
    std::istringstream ls (line);
    Eigen::Vector3d v;
    if (!(ls >> v.x () >> v.y () >> v.z ()) || !v.allFinite ())
      return numerics::Status::failure ("'" + path + "': bad vertex at line " + std::to_string (line_number));
    mesh.vertices.push_back (v);
  }

  mesh.triangles.reserve (static_cast<std::size_t> (nf));
  std::vector<long long> ids;
  for (long long f = 0; f < nf; ++f)
  {
    if (!nextDataLine (in, line, line_number))
      return numerics::Status::failure ("'" + path + "': file ends after " + std::to_string (f) + " of " + std::to_string (nf) + " faces");
    std::istringstream ls (line);
    long long n = 0;
    // A face lists each index after a space: more than half the line's length is a lie (fuzzing:
    // a face of 10^30 vertices was allocated first).
    if (!(ls >> n) || n < 3 || n > static_cast<long long> (line.size () / 2))
      return numerics::Status::failure ("'" + path + "': bad face at line " + std::to_string (line_number));
    ids.assign (static_cast<std::size_t> (n), 0);
    for (auto& id : ids)
      if (!(ls >> id) || id < 0 || id >= nv)
        return numerics::Status::failure ("'" + path + "': bad vertex index in face at line " + std::to_string (line_number));
    // Fan triangulation keeps the polygon's orientation.
    for (std::size_t k = 1; k + 1 < ids.size (); ++k)
      mesh.triangles.emplace_back (static_cast<int> (ids[0]), static_cast<int> (ids[k]),
                                   static_cast<int> (ids[k + 1]));
  }
  return numerics::Status::success ();
}

Status
loadPolygonMesh (const std::string& path, pcl::PolygonMesh& mesh)
{
  mesh = pcl::PolygonMesh ();
  const std::string ext = lowerExtension (path);
  if (ext == ".off")
  {
    numerics::IndexedMesh m;
    const Status s = readOFF (path, m);
    if (s.ok)
      toPolygonMesh (m, mesh);
    return s;
  }
  if (ext != ".ply" && ext != ".obj" && ext != ".vtk" && ext != ".stl")
    return Status::failure ("unsupported mesh format '" + path + "' (.ply, .obj, .vtk, .stl or .off)");
  if (ext == ".ply")
  {
    // Our own reader (PCL's crashes on crafted files: io/point_readers.h).
    detail::PlyLayout layout;
    std::string problem = detail::checkPlyFile (path, layout);
    try
    {
      if (problem.empty ())
        problem = detail::readPlyBody (path, layout, mesh.cloud, &mesh.polygons);
    }
    catch (const std::bad_alloc&)
    {
      problem = "too large for the memory available";
    }
    if (!problem.empty ())
    {
      mesh = pcl::PolygonMesh ();
      return Status::failure ("cannot read '" + path + "': not a valid PLY file: " + problem);
    }
    return Status::success ();
  }
  int rc = -1;
  {
    const ScopedPclVerbosity quiet;
    const int warnings = vtkObject::GetGlobalWarningDisplay ();
    vtkObject::GlobalWarningDisplayOff ();
    try
    {
      if (ext == ".obj")
        rc = pcl::io::loadOBJFile (path, mesh);
      else
        rc = pcl::io::loadPolygonFile (path, mesh) > 0 ? 0 : -1;
    }
    catch (const std::exception&)
    {
      rc = -1; // PCL's readers throw what they do not catch themselves
    }
    vtkObject::SetGlobalWarningDisplay (warnings);
  }
  if (rc < 0)
    return Status::failure ("cannot read '" + path + "' (not a valid " + ext.substr (1) + " file?)");
  return Status::success ();
}

Status
loadMesh (const std::string& path, numerics::IndexedMesh& mesh)
{
  mesh = numerics::IndexedMesh ();
  if (lowerExtension (path) == ".off")
    return readOFF (path, mesh);
  pcl::PolygonMesh pm;
  const Status s = loadPolygonMesh (path, pm);
  if (!s.ok)
    return s;
  const Status t = toIndexedMesh (pm, path, mesh);
  if (!t.ok)
    mesh = numerics::IndexedMesh ();
  return t;
}

Status
writeMesh (const std::string& path, const pcl::PolygonMesh& mesh, const Eigen::Vector3d& origin,
           const std::string& extension)
{
  const std::string ext = extension.empty () ? lowerExtension (path) : extension;
  if (ext != ".ply" && ext != ".obj" && ext != ".vtk" && ext != ".stl")
    return Status::failure ("unknown output extension of '" + path + "' (use .ply, .obj, .vtk or .stl)");
  pcl::PolygonMesh shifted;
  const pcl::PolygonMesh* to_write = &mesh;
  if (!origin.isZero () && ext != ".ply" && ext != ".vtk")
  {
    pcl::PointCloud<pcl::PointXYZ> vertices;
    pcl::fromPCLPointCloud2 (mesh.cloud, vertices);
    for (auto& v : vertices)
    {
      v.x = static_cast<float> (origin.x () + v.x);
      v.y = static_cast<float> (origin.y () + v.y);
      v.z = static_cast<float> (origin.z () + v.z);
    }
    pcl::toPCLPointCloud2 (vertices, shifted.cloud);
    shifted.polygons = mesh.polygons;
    to_write = &shifted;
  }
  bool ok = false;
  const pcl::PolygonMesh& mesh_out = *to_write;
  errno = 0; // the reason of a failed write: our writers check everything else before they open
  const int vtk_warnings = vtkObject::GetGlobalWarningDisplay ();
  vtkObject::GlobalWarningDisplayOff (); // VTK's STL writer reports a full disk itself
  try
  {
    const ScopedPclVerbosity quiet;
    if (ext == ".ply")
      ok = savePLYMesh (path, mesh, origin);
    else if (ext == ".obj")
      ok = pcl::io::saveOBJFile (path, mesh_out) == 0;
    else if (ext == ".vtk")
      ok = saveVTKMesh (path, mesh, origin);
    else
      ok = pcl::io::savePolygonFileSTL (path, mesh_out, true);
  }
  catch (const std::exception&)
  {
    ok = false; // PCL's writers throw pcl::IOException on some failures, return -1 on others
  }
  vtkObject::SetGlobalWarningDisplay (vtk_warnings);
  const int err = errno;
  std::error_code ec;
  if (!ok || !fs::is_regular_file (path, ec) || fs::file_size (path, ec) == 0)
    return Status::failure ("writing '" + path + "' failed" + (!ok && err != 0 ? std::string (": ") + std::strerror (err) : ""));
  return Status::success ();
}

Status
saveMesh (const std::string& path, const pcl::PolygonMesh& mesh, const Eigen::Vector3d& origin,
          const std::function<bool ()>& proceed)
{
  const std::string ext = lowerExtension (path);
  if (ext != ".ply" && ext != ".obj" && ext != ".vtk" && ext != ".stl")
    return Status::failure ("unknown output extension of '" + path + "' (use .ply, .obj, .vtk or .stl)");
  AtomicOutput tmp (path);
  Status s = tmp.open ();
  if (!s.ok)
    return s;
  s = writeMesh (tmp.writePath (), mesh, origin, ext);
  if (!s.ok)
  {
    // The reason ("File too large", "No space left on device"), named after the final path.
    const std::size_t reason = s.message.find ("' failed");
    return Status::failure ("writing '" + path + "' failed" +
                            (reason == std::string::npos ? std::string () : s.message.substr (reason + 8)));
  }
  if (proceed && !proceed ())
    return Status::failure ("writing '" + path + "' cancelled before the rename");
  return tmp.commit ();
}

} // namespace io
} // namespace pcl_ext
