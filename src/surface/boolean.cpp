// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/boolean.h>

#include <pcl_ext/surface/pcl_mesh.h>

namespace pcl_ext {

bool
booleanMesh (const numerics::ImplicitField& a, const numerics::ImplicitField& b, BooleanOperation op,
             pcl::PolygonMesh& output, double voxel_size, numerics::BooleanResult* result, std::string* error)
{
  output = pcl::PolygonMesh ();
  numerics::BooleanResult r;
  const numerics::Status s = numerics::combineFields (a, b, op, voxel_size, r);
  if (error)
    *error = s.message;
  if (!s.ok)
  {
    PCL_ERROR ("[pcl_ext::booleanMesh] %s\n", s.message.c_str ());
    if (result)
      *result = numerics::BooleanResult ();
    return false;
  }
  toPolygonMesh (r.mesh, r.field.frame (), output);
  if (result)
    *result = std::move (r);
  return true;
}

} // namespace pcl_ext
