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

#include <string>

namespace pcl_ext {
namespace io {

/** \brief The extension of \a path, lower case, with the dot (".pcd"). */
std::string lowerExtension (const std::string& path);

/** \brief A file written under a temporary name beside \a final_path (OUTPUT.tmp-<pid>, same
  * file system, so the rename is atomic) and renamed onto it by commit(); removed on destruction
  * otherwise. Readers of \a final_path never see a partial file. */
class AtomicOutput
{
public:
  explicit AtomicOutput (const std::string& final_path);
  ~AtomicOutput ();
  AtomicOutput (const AtomicOutput&) = delete;
  AtomicOutput& operator= (const AtomicOutput&) = delete;

  /** \brief Create the (empty) temporary file now, so that an unwritable directory fails before
    * a long computation. Failure message: "cannot write output 'FINAL': <strerror>". */
  numerics::Status open ();
  /** \brief Rename the temporary file onto the final path. Failure message: "cannot rename
    * 'TMP' to 'FINAL': <strerror>" (the temporary file is then removed). */
  numerics::Status commit ();
  const std::string& temporaryPath () const { return path_; }
  const std::string& finalPath () const { return final_; }

private:
  std::string final_, path_;
  bool committed_ = false;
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

/** \brief Write \a mesh to \a path as it is, by extension: .ply (binary), .obj, .vtk, .stl
  * (binary). With a non-zero \a origin the vertices are shifted by it: in double for .ply (binary
  * little-endian PLY with double x y z, since PCL's writer has float only), rounded to float for
  * the other formats. \a extension (".ply", ...) chooses the format when \a path is a temporary
  * name; empty: the extension of \a path. No temporary file: see saveMesh. */
numerics::Status writeMesh (const std::string& path, const pcl::PolygonMesh& mesh,
                            const Eigen::Vector3d& origin = Eigen::Vector3d::Zero (),
                            const std::string& extension = "");

/** \brief writeMesh through an AtomicOutput: \a path appears complete or not at all. Failure
  * message "writing 'PATH' failed" when the writer fails or leaves an empty file. */
numerics::Status saveMesh (const std::string& path, const pcl::PolygonMesh& mesh,
                           const Eigen::Vector3d& origin = Eigen::Vector3d::Zero ());

} // namespace io
} // namespace pcl_ext
