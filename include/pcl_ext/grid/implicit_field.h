// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>

#include <openvdb/openvdb.h>

#include <memory>

namespace pcl_ext {
namespace numerics {

/** \brief A signed implicit field on a sparse narrow band: negative inside, positive outside.
  *
  * The grid lives in the unit frame (openvdb::FloatGrid, level-set class, background = band half
  * width); the frame maps it to world coordinates. Outside the band the value is clamped to
  * +-background (the sign is still right).
  */
class ImplicitField
{
public:
  ImplicitField () = default;
  /** \brief A field given as a grid (unit frame). */
  ImplicitField (openvdb::FloatGrid::Ptr grid, Frame frame);
  /** \brief The signed distance to \a mesh (unit frame, closed), on a band of \a half_width voxels
    * of \a xform, built at the first query (reconstruct() does not pay for it). Thread safe. */
  static ImplicitField fromMesh (IndexedMesh mesh, openvdb::math::Transform::Ptr xform, float half_width,
                                 Frame frame);

  bool empty () const { return !state_; }
  /** \brief Signed distance at a world point, in world units (trilinear interpolation). */
  double signedDistance (const Eigen::Vector3d& world) const;
  /** \brief Band half width in world units. */
  double bandWidth () const;

  /** \brief The grid (unit frame), built now if it was deferred. */
  const openvdb::FloatGrid::Ptr& grid () const;
  const Frame& frame () const { return frame_; }
  void setFrame (const Frame& frame) { frame_ = frame; }

private:
  struct State;
  std::shared_ptr<State> state_;
  Frame frame_;
};

/** \brief Mesh the zero level set of \a grid (unit frame) into an indexed, outward-oriented
  * triangle mesh with shared vertices (quads split along the shorter diagonal).
  * Uses openvdb::tools::volumeToMesh. */
void meshNarrowBand (const openvdb::FloatGrid& grid, IndexedMesh& mesh);

} // namespace numerics
} // namespace pcl_ext
