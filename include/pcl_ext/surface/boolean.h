// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file boolean.h
  * \brief Boolean operations between data sets: the union, intersection or difference of two
  * reconstructions as one watertight surface, for pcl::LevelSetPDE and pcl::TVSpline alike (both
  * leave an implicit field, getImplicitField()).
  *
  * \code
  * pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  * lsp.setResolution (256);
  * pcl::PolygonMesh mesh;
  * if (!pcl_ext::reconstructBoolean (lsp, cloud_a, cloud_b, pcl_ext::BooleanOperation::Difference, mesh))
  *   ...; // PCL_ERROR said why; mesh is empty
  * \endcode
  * The fields are combined as in doc/LEVEL_SET_PDE.md section 5 (min / max of signed distances on
  * one grid, pcl_ext::numerics::combineFields); the seam is the exact crease of the two surfaces,
  * not smoothed.
  */

#include <pcl_ext/grid/field_boolean.h>
#include <pcl_ext/surface/vertex_attributes.h>

#include <pcl/PolygonMesh.h>
#include <pcl/console/print.h>

#include <string>

namespace pcl_ext {

using numerics::BooleanOperation;

/** \brief Mesh of \a a op \a b (world coordinates of the fields' frames, with vertex normals).
  * \param[in] voxel_size voxel of the combined grid in world units; <= 0 (default): the finer of
  *            the two fields' voxels.
  * \param[out] result when given: the combined field, the voxel, the mesh's component count.
  * \param[out] error when given: why it failed ("" on success).
  * \return false on failure, reported with PCL_ERROR; \a output is then empty. */
bool booleanMesh (const numerics::ImplicitField& a, const numerics::ImplicitField& b, BooleanOperation op,
                  pcl::PolygonMesh& output, double voxel_size = 0.0, numerics::BooleanResult* result = nullptr,
                  std::string* error = nullptr);

/** \brief Reconstruct \a a and \a b with \a method as configured (same parameters for both), then
  * mesh \a a op \a b with booleanMesh. \a method is any pcl_ext reconstruction (pcl::LevelSetPDE,
  * pcl::TVSpline); its input is \a b afterwards. The mesh gets the vertex attributes of both
  * clouds (vertex_attributes.h; sample_distance in voxels of the combined grid). A failed
  * reconstruction is reported (PCL_ERROR, "first cloud: ..." / "second cloud: ...") and gives an
  * empty \a output. */
template <typename Reconstruction, typename CloudPtr> bool
reconstructBoolean (Reconstruction& method, const CloudPtr& a, const CloudPtr& b, BooleanOperation op,
                    pcl::PolygonMesh& output, double voxel_size = 0.0, numerics::BooleanResult* result = nullptr,
                    std::string* error = nullptr)
{
  output = pcl::PolygonMesh ();
  numerics::ImplicitField fields[2];
  const CloudPtr clouds[2] = {a, b};
  for (int i = 0; i < 2; ++i)
  {
    pcl::PolygonMesh mesh;
    method.setInputCloud (clouds[i]);
    method.reconstruct (mesh);
    if (mesh.polygons.empty () || method.getImplicitField ().empty ())
    {
      const std::string why = std::string (i == 0 ? "first" : "second") + " cloud: " +
                              (method.getLastError ().empty () ? std::string ("no surface") : method.getLastError ());
      PCL_ERROR ("[pcl_ext::reconstructBoolean] %s\n", why.c_str ());
      if (error)
        *error = why;
      return false;
    }
    fields[i] = method.getImplicitField ();
  }
  numerics::BooleanResult r;
  const bool ok = booleanMesh (fields[0], fields[1], op, output, voxel_size, &r, error);
  if (ok)
  {
    // Colours / intensity (when the point type has them) and confidence from both clouds, the
    // distances in voxels of the combined grid.
    AttributeSamples samples = attributeSamples (*a);
    appendSamples (attributeSamples (*b), samples);
    VertexAttributeOptions opt;
    opt.cell = r.voxel;
    addVertexAttributes (samples, opt, output);
  }
  if (result)
    *result = std::move (r);
  if (a)
    output.header = a->header;
  return ok;
}

} // namespace pcl_ext
