// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file reconstruction_output.h
  * \brief What pcl::LevelSetPDE and pcl::TVSpline share around their reconstruction: the options
  * of the output PolygonMesh (vertex attributes, trim), the finest cell of the last run, and its
  * error and warnings. Both classes derive from it besides pcl::SurfaceReconstruction.
  */

#include <pcl_ext/surface/mesh_trimming.h>

#include <string>
#include <vector>

namespace pcl_ext {

class ReconstructionOutput
{
public:
  /** \brief Vertex attributes of the output PolygonMesh (pcl_ext/surface/vertex_attributes.h):
    * colour (rgb) and intensity interpolated from the nearest samples when the point type has them,
    * and the confidence of each vertex: sample_distance (to the nearest sample, in cells of the
    * finest level) and sample_density (samples per square cell). Default true; false gives x y z
    * and normals only. (The points-and-polygons overload of reconstruct() never has them.) */
  void setVertexAttributes (bool on) { vertex_attributes_ = on; }
  bool getVertexAttributes () const { return vertex_attributes_; }

  /** \brief Open the surface where there is no data (pcl_ext/surface/mesh_trimming.h): holes of
    * diameter up to \a max_hole_size (world units) stay closed, larger ones are cut open along the
    * line \a distance (world units) from the nearest input point; \a max_hole_size 0: every
    * hole is opened; \a distance 0: kTrimSpacings median point spacings. setTrim (0, 0)
    * (default) keeps the surface closed. Negative or non-finite values are an error at
    * reconstruct(). */
  void setTrim (double distance, double max_hole_size)
  {
    trim_.distance = distance;
    trim_.max_hole_size = max_hole_size;
  }
  const TrimOptions& getTrim () const { return trim_; }

  /** \brief World length of the finest cell of the last run: the unit of the sample_distance
    * vertex field (sample_density is per square cell); 0 before a run and after a failed one. */
  double getCellSize () const { return attribute_cell_; }

  /** \brief Why the last run produced no mesh ("" if it did). */
  const std::string& getLastError () const { return last_error_; }
  /** \brief What the last run warned about (each also reported with PCL_WARN): points skipped or
    * dropped as outliers, normals that look unoriented or were ignored, and the like. */
  const std::vector<std::string>& getLastWarnings () const { return last_warnings_; }

protected:
  ReconstructionOutput () = default;
  ~ReconstructionOutput () = default;

  bool vertex_attributes_ = true;
  TrimOptions trim_;
  std::vector<int> attribute_indices_; ///< the input points the last run used (for the attributes)
  double attribute_cell_ = 0.0;        ///< the world length of its finest cell
  std::string last_error_;
  std::vector<std::string> last_warnings_;
};

} // namespace pcl_ext
