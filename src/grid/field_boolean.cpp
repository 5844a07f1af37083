// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/grid/field_boolean.h>

#include <pcl_ext/geometry/mesh_topology.h>

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/ValueTransformer.h>

#include <algorithm>
#include <cmath>

namespace pcl_ext {
namespace numerics {

const char*
toString (BooleanOperation op)
{
  switch (op)
  {
  case BooleanOperation::Union: return "union";
  case BooleanOperation::Intersection: return "intersection";
  case BooleanOperation::Difference: return "difference";
  }
  return "?";
}

namespace {

/** World bounding box of the active voxels of \a f (false when it has none). */
bool
worldBox (const ImplicitField& f, Eigen::Vector3d& lo, Eigen::Vector3d& hi)
{
  const openvdb::FloatGrid::Ptr& g = f.grid ();
  if (!g || g->activeVoxelCount () == 0)
    return false;
  const openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox ();
  lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
  hi = -lo;
  for (int c = 0; c < 8; ++c)
  {
    const openvdb::Vec3d ijk ((c & 1) ? box.max ().x () : box.min ().x (), (c & 2) ? box.max ().y () : box.min ().y (),
                              (c & 4) ? box.max ().z () : box.min ().z ());
    const openvdb::Vec3d u = g->indexToWorld (ijk);
    const Eigen::Vector3d w = f.frame ().toWorld (Eigen::Vector3d (u.x (), u.y (), u.z ()));
    lo = lo.cwiseMin (w);
    hi = hi.cwiseMax (w);
  }
  return true;
}

/** The transform from \a f's grid index space to \a common's unit frame:
  * common = (frame.toWorld (unit) - common.center) / common.scale. */
openvdb::math::Transform::Ptr
indexToCommon (const ImplicitField& f, const Frame& common)
{
  openvdb::math::Transform::Ptr xform = f.grid ()->transform ().copy ();
  xform->postScale (f.frame ().scale / common.scale);
  const Eigen::Vector3d shift = (f.frame ().center - common.center) / common.scale;
  xform->postTranslate (openvdb::Vec3d (shift.x (), shift.y (), shift.z ()));
  return xform;
}

/** Multiply every value of \a g (voxels, tiles, background) by \a factor. */
void
scaleValues (openvdb::FloatGrid& g, float factor)
{
  const float background = g.background () * factor;
  openvdb::tools::foreach (g.beginValueAll (), [factor] (const openvdb::FloatGrid::ValueAllIter& it) {
    it.setValue (*it * factor);
  });
  g.tree ().root ().setBackground (background, false);
}

/** A copy of \a f's grid on its own lattice, seen in \a common's unit frame (values in its units). */
openvdb::FloatGrid::Ptr
copyInCommon (const ImplicitField& f, const Frame& common)
{
  openvdb::FloatGrid::Ptr g = f.grid ()->deepCopy ();
  scaleValues (*g, static_cast<float> (f.frame ().scale / common.scale));
  g->setTransform (indexToCommon (f, common));
  g->setGridClass (openvdb::GRID_LEVEL_SET);
  return g;
}

/** \a f resampled onto \a target (a lattice of \a common's unit frame; a coarser one is rebuilt):
  * trilinear interpolation of the band (openvdb::tools::GridTransformer), then the signs of the
  * rest by a signed flood fill; values in the common frame's units. The fields are smooth at the
  * scale of a voxel (distances, or TVSpline's spline values), so interpolation moves the zero set
  * by O(h^2 curvature): no rebuild through a mesh (levelSetRebuild costs 20 times as much). */
openvdb::FloatGrid::Ptr
resample (const ImplicitField& f, const Frame& common, const openvdb::math::Transform& target)
{
  openvdb::FloatGrid::Ptr view = f.grid ()->copy (); // the same tree, through another transform
  view->setTransform (indexToCommon (f, common));
  view->setGridClass (openvdb::GRID_LEVEL_SET);
  if (target.voxelSize ()[0] > 1.0001 * view->voxelSize ()[0])
  {
    // A coarser lattice (a voxel given, or far-apart inputs): interpolation would lose the narrow
    // band's zero crossings; rebuild through the zero set instead (distances in the common frame).
    openvdb::FloatGrid::Ptr out = openvdb::tools::levelSetRebuild (*view, 0.f, 3.f, &target);
    out->setGridClass (openvdb::GRID_LEVEL_SET);
    return out;
  }
  openvdb::FloatGrid::Ptr out = openvdb::FloatGrid::create (view->background ());
  out->setTransform (target.copy ());
  out->setGridClass (openvdb::GRID_LEVEL_SET);
  openvdb::util::NullInterrupter interrupter;
  // Not resampleToMatch: for a level set it rebuilds through a mesh. The transforms are
  // similarities, and the values are rescaled below, as doResampleToMatch requires.
  openvdb::tools::doResampleToMatch<openvdb::tools::BoxSampler> (*view, *out, interrupter);
  scaleValues (*out, static_cast<float> (f.frame ().scale / common.scale));
  return out;
}

} // namespace

Status
combineFields (const ImplicitField& a, const ImplicitField& b, BooleanOperation op, double voxel_size,
               BooleanResult& out)
{
  out = BooleanResult ();
  Eigen::Vector3d lo_a, hi_a, lo_b, hi_b;
  if (a.empty () || !worldBox (a, lo_a, hi_a))
    return Status::failure ("the first field is empty (no successful reconstruction)");
  if (b.empty () || !worldBox (b, lo_b, hi_b))
    return Status::failure ("the second field is empty (no successful reconstruction)");
  const double voxel_a = a.grid ()->voxelSize ()[0] * a.frame ().scale;
  const double voxel_b = b.grid ()->voxelSize ()[0] * b.frame ().scale;
  if (!(voxel_size > 0.0))
    voxel_size = std::min (voxel_a, voxel_b);
  if (!std::isfinite (voxel_size) || !(voxel_size > 0.0))
    return Status::failure ("the voxel size of the combined grid must be finite and positive");

  // The common frame: the box of both bands (longest side 1), so that far-away inputs keep
  // their precision in the unit frame as everywhere else.
  const Eigen::Vector3d lo = lo_a.cwiseMin (lo_b), hi = hi_a.cwiseMax (hi_b);
  Frame common;
  common.center = 0.5 * (lo + hi);
  common.scale = (hi - lo).maxCoeff ();
  if (!(common.scale > 0.0))
    common.scale = 1.0;
  voxel_size = std::max (voxel_size, common.scale / kMaxBooleanCells);
  const double h = voxel_size / common.scale;

  // A field whose voxel is the combined one keeps its lattice (a copy, no resampling) and the
  // other is rebuilt on it; otherwise both are rebuilt on a lattice of the requested voxel.
  openvdb::FloatGrid::Ptr ga, gb;
  const auto same = [voxel_size] (double v) { return std::abs (v - voxel_size) <= 1e-9 * voxel_size; };
  if (same (voxel_a))
  {
    ga = copyInCommon (a, common);
    gb = resample (b, common, ga->transform ());
  }
  else if (same (voxel_b))
  {
    gb = copyInCommon (b, common);
    ga = resample (a, common, gb->transform ());
  }
  else
  {
    openvdb::math::Transform::Ptr target = openvdb::math::Transform::createLinearTransform (h);
    ga = resample (a, common, *target);
    gb = resample (b, common, *target);
  }
  switch (op)
  {
  case BooleanOperation::Union: openvdb::tools::csgUnion (*ga, *gb); break;
  case BooleanOperation::Intersection: openvdb::tools::csgIntersection (*ga, *gb); break;
  case BooleanOperation::Difference: openvdb::tools::csgDifference (*ga, *gb); break;
  }

  meshNarrowBand (*ga, out.mesh);
  // Where the two surfaces touch or coincide, the combination can leave slivers thinner than a
  // voxel: components no larger than two voxels are not resolved by this grid.
  removeSmallComponents (out.mesh, 2.0 * h);
  if (out.mesh.empty ())
  {
    switch (op)
    {
    case BooleanOperation::Union: return Status::failure ("the union of the two surfaces is empty");
    case BooleanOperation::Intersection:
      return Status::failure ("the intersection of the two surfaces is empty: they do not overlap");
    case BooleanOperation::Difference:
      return Status::failure ("the difference is empty: the first surface lies inside the second");
    }
  }
  std::vector<int> label;
  out.components = static_cast<int> (labelComponents (out.mesh, label));
  out.voxel = voxel_size;
  out.field = ImplicitField (ga, common);
  return Status::success ();
}

} // namespace numerics
} // namespace pcl_ext
