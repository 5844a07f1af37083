// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file mesh_io.h
  * \brief Triangle meshes from and to files by extension, and atomic output (library pcl_ext_io).
  *
  * One reader for every mesh the project reads (ground truth, reconstructions, the viewer's
  * files) and one writer for every mesh it writes. Errors: a numerics::Status with a one-line
  * message.
  */

#include <pcl_ext/core/types.h>

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <functional>
#include <string>

namespace pcl_ext {
namespace io {

/** \brief The extension of \a path, lower case, with the dot (".pcd"). */
std::string lowerExtension (const std::string& path);

/** \brief A file that appears complete or not at all.
  *
  * The writers (PCL's, VTK's, ours; none of PCL's checks its writes) write to writePath(), an
  * in-memory file. commit() copies it into a temporary file beside \a final_path (OUTPUT.tmp-<pid>,
  * or DIR/.pcl_ext-<pid>.tmp when that name would be too long; same file system, so the rename is
  * atomic) with every write checked, then fsync and close checked, and only then renames it onto
  * \a final_path. A full disk, a file-size limit or an I/O error therefore fails commit() with the
  * reason, and the temporary file is removed (also on destruction without commit). */
class AtomicOutput
{
public:
  explicit AtomicOutput (const std::string& final_path);
  ~AtomicOutput ();
  AtomicOutput (const AtomicOutput&) = delete;
  AtomicOutput& operator= (const AtomicOutput&) = delete;

  /** \brief Create the temporary file and the in-memory file now, so that an unwritable
    * directory, or a final path that is a directory, fails before a long computation. Failure
    * message: "cannot write output 'FINAL': <reason>". */
  numerics::Status open ();
  /** \brief Where the writers write (a path to the in-memory file; valid after open()). */
  const std::string& writePath () const { return staging_; }
  /** \brief Copy what was written into the temporary file, sync, close, rename onto the final
    * path. Failure message: "cannot write output 'FINAL': <strerror>" or "cannot rename ...". */
  numerics::Status commit ();
  const std::string& temporaryPath () const { return path_; }
  const std::string& finalPath () const { return final_; }

private:
  void closeAll ();

  std::string final_, path_, staging_;
  int fd_ = -1, staging_fd_ = -1;
  bool created_ = false, committed_ = false;
};

/** \brief Read an ASCII OFF file ("OFF" or "COFF" header, optional '#' comments, polygons of any
  * size, fan-triangulated). Vertex lines may carry extra values (colours): only the first three
  * are used. */
numerics::Status readOFF (const std::string& path, numerics::IndexedMesh& mesh);

/** \brief Read a mesh as PCL does: .ply (pcl::io::loadPLYFile), .obj, .vtk, .stl (through VTK),
  * and .off (readOFF). PCL's and VTK's own messages are silenced; the failure is the Status. A
  * file without faces is not an error here (a point-only .ply gives a mesh with no polygons). */
numerics::Status loadPolygonMesh (const std::string& path, pcl::PolygonMesh& mesh);

/** \brief Read a triangle mesh (any format of loadPolygonMesh; polygons fan-triangulated, vertex
  * positions as the file's float x y z). Fails on a vertex index out of range. */
numerics::Status loadMesh (const std::string& path, numerics::IndexedMesh& mesh);

/** \brief Write \a mesh to \a path as it is, by extension: .ply (binary little-endian, pcl_ext's
  * writer: every vertex field, so the colours, intensity and confidence of vertex_attributes.h
  * too, PCL's packed rgb as uchar red green blue), .vtk (legacy ASCII polydata, pcl_ext's writer:
  * double POINTS, NORMALS, COLOR_SCALARS and one SCALARS array per other field), .obj and .stl
  * (PCL's and VTK's writers: positions and faces, OBJ normals). With a non-zero \a origin the
  * vertices are shifted by it: in double for .ply and .vtk, rounded to float for the other
  * formats. \a extension (".ply", ...) chooses the format when \a path is a temporary name;
  * empty: the extension of \a path. No temporary file: see saveMesh. */
numerics::Status writeMesh (const std::string& path, const pcl::PolygonMesh& mesh,
                            const Eigen::Vector3d& origin = Eigen::Vector3d::Zero (),
                            const std::string& extension = "");

/** \brief writeMesh through an AtomicOutput: \a path appears complete or not at all. Failure
  * message "writing 'PATH' failed" when the writer fails or leaves an empty file, the
  * AtomicOutput's message when the file system refuses it (full, size limit, I/O error).
  * \param[in] proceed when given, asked after the write and before the rename: false leaves
  *            nothing (message "cancelled before the rename"; e.g. a tool interrupted meanwhile). */
numerics::Status saveMesh (const std::string& path, const pcl::PolygonMesh& mesh,
                           const Eigen::Vector3d& origin = Eigen::Vector3d::Zero (),
                           const std::function<bool ()>& proceed = {});

} // namespace io
} // namespace pcl_ext
