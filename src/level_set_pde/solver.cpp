// SPDX-License-Identifier: BSD-3-Clause
//
// LevelSetPDE driver: initialisation (winding number on a sparse octree with oriented normals,
// winding_interior.cpp; else dense tagging with closing on the coarsest level), coarse-to-fine
// semi-implicit co-volume flow on a sparse narrow band, meshing and projection (doc/LEVEL_SET_PDE.md
// sections 1-4 and 7).
#include <pcl_ext/level_set_pde/co_volume.h>
#include <pcl_ext/core/timing.h>
#include <pcl_ext/level_set_pde/solver.h>

#include <pcl_ext/core/memory.h>
#include <pcl_ext/grid/vertex_projection.h>
#include <pcl_ext/geometry/mesh_fairing.h>
#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/geometry/sample_coverage.h>
#include <pcl_ext/geometry/winding_number.h>

#include <pcl_ext/core/parallel.h>
#include "level_set_pde/closing_interior.h"
#include "level_set_pde/digital_topology.h"
#include "level_set_pde/punched_walls.h"
#include "grid/level_grid.h"
#include "level_set_pde/winding_interior.h"

#include <openvdb/math/Half.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/LevelSetTracker.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/TopologyToLevelSet.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <iomanip>
#include <queue>
#include <sstream>

namespace pcl_ext {
namespace numerics {

namespace {

/// estimateLevelSetPDEBytes: what a first run adds whatever its size (thread pools, OpenVDB's
/// tables, allocator arenas), bytes per sample and per cell of the finest surface. Relative least
/// squares (the per-sample cost fixed at 300 B: the corpus' sample counts are too alike to fit it)
/// over 28 LevelSetPDE runs of the corpus (bunny00, elephant, hand, homer clean / noise / holes /
/// no normals; bunny00, elephant, fandisk, hand, dino, homer sparse / outliers: 4 000 - 51 000
/// points, 72 - 456 cells) and the three spheres of the tests: within 15 % on 28 of the 31, the
/// worst +18 % (fandisk-outliers) and -17 %; doc/ARCHITECTURE.md, "Memory".
constexpr double kLevelSetBaseBytes = 23e6;
constexpr double kLevelSetBytesPerPoint = 300.0;
constexpr double kLevelSetBytesPerSurfaceCell = 620.0;
/// The data projection moves a vertex only when a sample lies within this many spacings of it
/// (farther: a filled hole, left to the fairing).
constexpr double kDataProjectionSupport = 2.0;


using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::Int32Grid;
using Clock = std::chrono::steady_clock;
using detail::centre;
using detail::kBatchBlockVoxels;
/// Lazily evaluated RBF distance d and oriented curvature kappa on the voxels of one level, in one
/// grid of (d, kappa) pairs (one tree instead of two: they always share their topology), each
/// pair as two half floats in 32 bits, d in voxels and kappa in 1 / voxels: 4 bytes a voxel
/// instead of 8 in the flow's memory peak. The flow uses d only clamped to
/// [min_weight, max_hole_fill] voxels (1e-3 ... 8) and kappa within +-1 / voxel, where a half's
/// relative rounding is below 5e-4.
class DistanceCache
{
public:
  DistanceCache (const RbfDistance& rbf, openvdb::math::Transform::Ptr xform)
    : rbf_ (rbf), xform_ (std::move (xform)), dk_ (Int32Grid::create (pack (-1.f, 0.f)))
  {}

  /// d (voxels; < 0: not evaluated) and kappa (1 / voxels) packed into one grid value.
  static int32_t pack (float d_voxels, float kappa_voxels)
  {
    const uint32_t bits = static_cast<uint32_t> (openvdb::math::half (d_voxels).bits ()) |
                          (static_cast<uint32_t> (openvdb::math::half (kappa_voxels).bits ()) << 16);
    int32_t v;
    std::memcpy (&v, &bits, sizeof (v));
    return v;
  }
  static float distanceVoxels (int32_t v) { return unpackHalf (static_cast<uint16_t> (static_cast<uint32_t> (v) & 0xffffu)); }
  static float curvatureVoxels (int32_t v) { return unpackHalf (static_cast<uint16_t> (static_cast<uint32_t> (v) >> 16)); }

  /// Voxel size of the grid the cache is for.
  double voxelSize () const { return xform_->voxelSize ()[0]; }

  /// Make sure d is known on the band of \a u and its 26-neighbour ring, kappa on the band (with
  /// \a within, on the band's voxels in it only).
  void ensure (const FloatGrid& u, const openvdb::MaskGrid* within = nullptr)
  {
    openvdb::MaskGrid mask;
    mask.tree ().topologyUnion (u.tree ());
    if (within)
      mask.tree ().topologyIntersection (within->tree ());
    openvdb::tools::dilateActiveValues (mask.tree (), 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                        openvdb::tools::IGNORE_TILES);
    const double h = xform_->voxelSize ()[0];
    auto acc = dk_->getAccessor ();
    // In chunks of the mask's voxels (tree order keeps them compact in space), evaluated as they
    // are collected: neither the list of voxels to evaluate nor the temporaries grow with the band.
    constexpr std::size_t kChunk = 1 << 16;
    std::vector<Coord> todo;
    todo.reserve (kChunk);
    std::vector<Eigen::Vector3d> x, grad;
    std::vector<RbfSample> samples;
    auto evaluate = [&] () {
      const long n = static_cast<long> (todo.size ());
      x.resize (n);
      grad.resize (n);
      detail::parallelChunks (n, 1024, [&] (long begin, long end) {
        auto uacc = u.getConstAccessor ();
        for (long i = begin; i < end; ++i)
        {
          const Coord& c = todo[i];
          x[i] = centre (*xform_, c);
          // grad u by central differences orients the curvature outward (u < 0 inside).
          grad[i] = Eigen::Vector3d (
              uacc.getValue (c.offsetBy (1, 0, 0)) - uacc.getValue (c.offsetBy (-1, 0, 0)),
              uacc.getValue (c.offsetBy (0, 1, 0)) - uacc.getValue (c.offsetBy (0, -1, 0)),
              uacc.getValue (c.offsetBy (0, 0, 1)) - uacc.getValue (c.offsetBy (0, 0, -1)));
        }
      });
      rbf_.evaluateBatch (x, grad, true, kBatchBlockVoxels * h, samples);
      for (long i = 0; i < n; ++i)
      {
        const RbfSample& smp = samples[i];
        // Curvatures the grid cannot represent (|kappa| > 1/h) come from extrapolated patches,
        // not from the data: clamp them. Only trusted where the RBF supports it.
        const float kappa = (smp.supported && grad[i].squaredNorm () > 1e-12 * h * h)
                                ? static_cast<float> (std::clamp (smp.curvature, -1.0 / h, 1.0 / h))
                                : 0.f;
        // d beyond 1000 voxels only ever reads as "far" (the weight is capped at max_hole_fill).
        acc.setValue (todo[i], pack (static_cast<float> (std::min (smp.distance / h, 1000.0)), static_cast<float> (kappa * h)));
      }
      todo.clear ();
    };
    for (auto it = mask.tree ().cbeginValueOn (); it; ++it)
      if (distanceVoxels (acc.getValue (it.getCoord ())) < 0.f)
      {
        todo.push_back (it.getCoord ());
        if (todo.size () == kChunk)
          evaluate ();
      }
    if (!todo.empty ())
      evaluate ();
  }

  /// (d, kappa) per voxel, packed (distanceVoxels, curvatureVoxels); d < 0 where not evaluated.
  const Int32Grid& field () const { return *dk_; }

private:
  static float unpackHalf (uint16_t bits)
  {
    openvdb::math::half x;
    x.setBits (bits);
    return static_cast<float> (x);
  }

  const RbfDistance& rbf_;
  openvdb::math::Transform::Ptr xform_;
  Int32Grid::Ptr dk_;
};

/// The unknowns of one step: the active voxels of u, numbered in tree order, and their face
/// neighbours (rows, or -1 outside the band) into \a nbr, found once per band: the steps between
/// two re-distancings share them, and the index grid that found them is not kept (it would be one
/// more full-leaf tree at the memory peak). A row's voxel is its leaf's origin and a 9-bit offset
/// in the leaf (2 bytes a row instead of a 12-byte coordinate).
struct Band
{
  /// First row of each leaf node (8^3 voxels) of the band, and the row count at the end: the rows
  /// are in tree order, one leaf after another.
  std::vector<long> leaf_first;
  std::vector<Coord> leaf_origin;  ///< per leaf, its first voxel (coordinates & ~7)
  std::vector<uint16_t> offset;    ///< per row, (x & 7) << 6 | (y & 7) << 3 | (z & 7)

  /// The active voxels of \a u (with \a within, those in it only: the others are Dirichlet data).
  Band (const FloatGrid& u, std::vector<int32_t>& nbr, const openvdb::MaskGrid* within = nullptr)
  {
    Int32Grid::Ptr index = Int32Grid::create (-1);
    index->tree ().topologyUnion (u.tree ());
    index->tree ().voxelizeActiveTiles ();
    if (within)
      index->tree ().topologyIntersection (within->tree ());
    offset.reserve (index->activeVoxelCount ());
    int32_t id = 0;
    for (auto it = index->tree ().beginValueOn (); it; ++it)
    {
      it.setValue (id++);
      const Coord c = it.getCoord ();
      if (leaf_origin.empty () || (c & ~7) != leaf_origin.back ())
      {
        leaf_first.push_back (static_cast<long> (offset.size ()));
        leaf_origin.push_back (c & ~7);
      }
      offset.push_back (static_cast<uint16_t> (((c[0] & 7) << 6) | ((c[1] & 7) << 3) | (c[2] & 7)));
    }
    leaf_first.push_back (static_cast<long> (offset.size ()));
    nbr.assign (6 * offset.size (), -1);
    detail::parallelChunks (leaves (), 16, [&] (long leaf_begin, long leaf_end) {
      auto iacc = index->getConstAccessor ();
      for (long leaf = leaf_begin; leaf < leaf_end; ++leaf)
        for (long r = leaf_first[leaf]; r < leaf_first[leaf + 1]; ++r)
        {
          const Coord p = coord (leaf, r);
          for (int z = 0; z < 6; ++z)
            nbr[6 * r + z] = iacc.getValue (p.offsetBy (kFaceOffsets[z][0], kFaceOffsets[z][1], kFaceOffsets[z][2]));
        }
    });
  }

  long size () const { return static_cast<long> (offset.size ()); }
  long leaves () const { return static_cast<long> (leaf_origin.size ()); }
  /// The voxel of row \a r of leaf \a leaf.
  Coord coord (long leaf, long r) const
  {
    const int o = offset[r];
    return leaf_origin[leaf].offsetBy (o >> 6, (o >> 3) & 7, o & 7);
  }
};

struct StepSettings
{
  double h, tau, eps, g_min, g_max;
  bool compensate;
};

/// Assemble the semi-implicit system of one step (doc/LEVEL_SET_PDE.md section 3) and return the
/// discrete energy sum_T g_T |grad u_T|_eps |T| of the current u.
double
assemble (const FloatGrid& u, const Band& band, const DistanceCache& cache, const StepSettings& s,
          BandSystem& sys, std::vector<float>& x0)
{
  const long n = band.size ();
  sys.diag.assign (n, 0.f);
  sys.rhs.assign (n, 0.f);
  sys.off.assign (3 * n, 0.f);
  x0.resize (n);
  const double h2 = s.h * s.h;
  const double tet_volume = s.h * h2 / 12.0; // octahedron over a face (h^3/3) cut into 4
  const long leaves = band.leaves ();
  // Leaf by leaf: u and g on the leaf and a one-voxel margin are read once into dense blocks of
  // 10^3 (the 27-point neighbourhoods of its voxels then come from there, not from 54 tree
  // lookups per voxel).
  constexpr int kPad = 10;
  return detail::parallelSum<double> (leaves, 4, [&] (long leaf_begin, long leaf_end) {
    double energy = 0.0;
    auto uacc = u.getConstAccessor ();
    auto dacc = cache.field ().getConstAccessor ();
    double uu[27], gg[27];
    std::vector<double> ub (kPad * kPad * kPad), gb (kPad * kPad * kPad);
    CoVolumeStencil st;
    for (long leaf = leaf_begin; leaf < leaf_end; ++leaf)
    {
      const Coord origin = band.leaf_origin[leaf].offsetBy (-1, -1, -1);
      for (int k = 0, m = 0; k < kPad; ++k)
        for (int j = 0; j < kPad; ++j)
          for (int i = 0; i < kPad; ++i, ++m)
          {
            const Coord c = origin.offsetBy (i, j, k);
            ub[m] = uacc.getValue (c);
            const float d = DistanceCache::distanceVoxels (dacc.getValue (c));
            gb[m] = d < 0.f ? s.g_max : std::clamp (static_cast<double> (d) * s.h, s.g_min, s.g_max);
          }
      for (long r = band.leaf_first[leaf]; r < band.leaf_first[leaf + 1]; ++r)
      {
        const Coord p = band.coord (leaf, r);
        const int base = (p[0] - origin[0]) + kPad * ((p[1] - origin[1]) + kPad * (p[2] - origin[2]));
        for (int k = -1, m = 0; k <= 1; ++k)
          for (int j = -1; j <= 1; ++j)
            for (int i = -1; i <= 1; ++i, ++m)
            {
              const int at = base + i + kPad * (j + kPad * k);
              uu[m] = ub[at];
              gg[m] = gb[at];
            }
        computeStencil (uu, s.h, s.eps, st);
        double gc[8];
        for (int c = 0; c < 8; ++c)
          gc[c] = cornerValue (gg, c);
        double diag = 0.0, rhs = 0.0;
        for (int z = 0; z < 6; ++z)
        {
          const int qi = 13 + kFaceOffsets[z][0] + 3 * kFaceOffsets[z][1] + 9 * kFaceOffsets[z][2];
          double a = 0.0, e = 0.0;
          for (int l = 0; l < 4; ++l)
          {
            int c0, c1;
            faceCorners (z, l, c0, c1);
            const double gT = 0.25 * (gg[13] + gg[qi] + gc[c0] + gc[c1]);
            a += gT / st.grad_eps[z][l];
            e += gT * st.grad_eps[z][l];
          }
          a *= 0.25 * s.tau;
          const int32_t q = sys.nbr[6 * r + z];
          // Each face once: the + faces of every band voxel, and - faces towards Dirichlet voxels.
          if ((z % 2) == 1 || q < 0)
            energy += e * tet_volume;
          diag += a;
          if (q >= 0)
          {
            // The + faces only: the matrix is symmetric, a - face is its neighbour's + face.
            if ((z % 2) == 1)
              sys.off[3 * r + z / 2] = static_cast<float> (a);
          }
          else
            rhs += a * uu[qi];
        }
        const double mh2 = st.m * h2;
        sys.diag[r] = static_cast<float> (diag + mh2);
        rhs += mh2 * uu[13];
        if (s.compensate)
          rhs -= s.tau * h2 * gg[13] * DistanceCache::curvatureVoxels (dacc.getValue (p)) / s.h;
        sys.rhs[r] = static_cast<float> (rhs);
        x0[r] = static_cast<float> (uu[13]);
      }
    }
    return energy;
  });
}

/// The RBF projection stops for a vertex whose Newton step was shorter than this (voxels).
constexpr double kConvergedStepVoxels = 0.05;

/// A voxel whose erosion the simple-point test refused stays inside at most this deep (voxels).
constexpr double kKeptInsideVoxels = 0.25;

/// Write the step's solution \a x into \a u. With \a simple_erosion, a voxel the step moves from
/// inside (u < 0) to outside does so only where it is a simple point of the inside once every
/// other update is in (in tree order, one after another, so that each is tested on the set the
/// earlier ones left): the flow may grow the inside freely (close handles, merge parts) but not
/// erode through it (split a thin part, punch a hole in a thin wall, cut a handle). The refused
/// ones keep u = max(u, -\a keep). Counts the erosions tested and accepted (\a eroded) and
/// refused (\a kept). With \a grow_without_joining, a voxel the step moves from outside to inside
/// does so only where it touches one part of the inside (detail::joinsOnePart); the refused ones
/// keep u = min(u, \a keep) and are counted in \a unjoined.
void
update (FloatGrid& u, const Band& band, const std::vector<float>& x, bool simple_erosion, float keep,
        std::size_t& eroded, std::size_t& kept, bool grow_without_joining, std::size_t& unjoined)
{
  auto acc = u.getAccessor ();
  std::vector<std::pair<Coord, float>> erode, dilate;
  for (long leaf = 0; leaf < band.leaves (); ++leaf)
    for (long r = band.leaf_first[leaf]; r < band.leaf_first[leaf + 1]; ++r)
    {
      const Coord c = band.coord (leaf, r);
      if (simple_erosion && x[r] >= 0.f && acc.getValue (c) < 0.f)
        erode.emplace_back (c, x[r]);
      else if (grow_without_joining && x[r] < 0.f && acc.getValue (c) >= 0.f)
        dilate.emplace_back (c, x[r]);
      else
        acc.setValueOnly (c, x[r]);
    }
  // Growth that touches one part only (in tree order, each on the set the earlier ones left): the
  // flow may close tunnels but not fuse two surfaces a gap apart (a handle, or a merge of parts).
  for (const auto& [c, value] : dilate)
  {
    detail::Neighbourhood in;
    for (int k = 0, m = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i, ++m)
          in[m] = acc.getValue (c.offsetBy (i - 1, j - 1, k - 1)) < 0.f;
    if (detail::joinsOnePart (in))
      acc.setValueOnly (c, value);
    else
    {
      acc.setValueOnly (c, std::min (acc.getValue (c), keep));
      ++unjoined;
    }
  }
  // Simple with either pairing of connectivities (the inside 26- and the outside 6-connected, and
  // the reverse): marching cubes meshes voxels that touch only at an edge or a corner as joined or
  // apart depending on the values, so an erosion must change the topology under neither.
  detail::Neighbourhood inside, outside;
  for (const auto& [c, value] : erode)
  {
    for (int k = 0, m = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i, ++m)
        {
          inside[m] = acc.getValue (c.offsetBy (i - 1, j - 1, k - 1)) < 0.f;
          outside[m] = !inside[m];
        }
    if (detail::isSimplePoint (inside) && detail::isSimplePoint (outside))
    {
      acc.setValueOnly (c, value);
      ++eroded;
    }
    else
    {
      acc.setValueOnly (c, std::max (acc.getValue (c), -keep));
      ++kept;
    }
  }
}

/// RMS motion of the zero level set in one step, in voxels: the distance to the surface
/// u / |grad u| before (\a before, not yet updated) and after, at band voxels within one voxel of it. (Our convergence measure:
/// the flow keeps compressing the level sets around the data and re-distancing resets them, so the
/// plain ||u^n - u^{n-1}|| / ||u^{n-1}|| over the band never settles even when the surface has.)
double
interfaceMotion (const BandSystem& sys, const Band& band, const FloatGrid& before, const std::vector<float>& after,
                 double h)
{
  double sum = 0.0;
  std::size_t count = 0;
  auto bacc = before.getConstAccessor ();
  auto distance = [h] (double u, const Eigen::Vector3d& g) { return u / std::max (0.5 * g.norm () / h, 0.1); };
  for (long leaf = 0; leaf < band.leaves (); ++leaf)
    for (long r = band.leaf_first[leaf]; r < band.leaf_first[leaf + 1]; ++r)
    {
      const Coord p = band.coord (leaf, r);
      const float b = bacc.getValue (p);
      if (std::abs (b) >= h)
        continue;
      const int32_t* nb = &sys.nbr[6 * r];
      if (std::min ({nb[0], nb[1], nb[2], nb[3], nb[4], nb[5]}) < 0)
        continue;
      // Before: u at the face neighbours p +- e (rows nb); after: the solution at those rows.
      auto ub = [&] (int z) { return bacc.getValue (p.offsetBy (kFaceOffsets[z][0], kFaceOffsets[z][1], kFaceOffsets[z][2])); };
      const Eigen::Vector3d gb (ub (1) - ub (0), ub (3) - ub (2), ub (5) - ub (4));
      const Eigen::Vector3d ga (after[nb[1]] - after[nb[0]], after[nb[3]] - after[nb[2]], after[nb[5]] - after[nb[4]]);
      const double d = distance (after[r], ga) - distance (b, gb);
      sum += d * d;
      ++count;
    }
  return count > 0 ? std::sqrt (sum / count) / h : 0.0;
}

/// One semi-implicit step's system on \a band: assembled (its energy appended to \a stats),
/// solved by PCG into \a x, and the interface motion it makes measured; \a u is not updated.
void
solveStep (const FloatGrid& u, const Band& band, const DistanceCache& cache, const StepSettings& settings,
           const LevelSetPDEParameters& p, BandSystem& sys, std::vector<float>& x, LevelStatistics& stats)
{
  auto t_phase = Clock::now ();
  stats.energy.push_back (assemble (u, band, cache, settings, sys, x));
  stats.assemble_seconds += secondsSince (t_phase);
  t_phase = Clock::now ();
  const SolverReport rep = solvePCG (sys, x, p.solver_tolerance, p.solver_max_iterations);
  stats.solve_seconds += secondsSince (t_phase);
  stats.solver_iterations += rep.iterations;
  stats.max_solver_residual = std::max (stats.max_solver_residual, rep.relative_residual);
  stats.interface_motion = interfaceMotion (sys, band, u, x, settings.h);
}

/// Components of the initial surface smaller than this along every axis (voxels of the first
/// level run) are not counted as parts (LevelSetPDEResult::initial_components).
constexpr double kInitialPartVoxels = 4.0;

/// Raising an automatic resolution for a winding number that encloses no volume (parts thinner
/// than its plane layer): each grid this much finer (rounded to a multiple of 8 cells, at least
/// 8 more), at most this many grids, up to LevelSetPDEParameters::max_thin_raise times the chosen.
constexpr double kRaiseFactor = 1.1;
constexpr int kRaiseAttempts = 4;

/// Local refinement (refine_levels): samples averaged over themselves and their nearest others
/// (noise), a sample asks when its average lies farther than refine_distance voxels from the
/// level's surface (|u| / |grad u|) and at least kRefineAskingNeighbours of those neighbours ask
/// too (single strays do not); a level needs max(kRefineMinSamples, kRefineMinShare N) of them.
constexpr int kRefineNeighbours = 8;
constexpr int kRefineAskingNeighbours = 3;
constexpr std::size_t kRefineMinSamples = 16;
constexpr double kRefineMinShare = 0.001;
/// The refined region: the fine voxels within this many coarse voxels of an asking sample, in
/// whole 8^3 leaves.
constexpr int kRefineMarginVoxels = 3;

/// The voxels of the fine winding-number inside \a inside (on the refinement region) that the
/// coarse level's surface \a u lost: the components (6-connected) of its voxels outside u that
/// reach farther than one coarse voxel from u's surface and touch u's inside. (The rest - the layer within a voxel
/// outside, the shell around each sample - is the start's offset, which the coarse flow already
/// removed; added back it grows bumps and arches between samples.)
openvdb::MaskGrid::Ptr
lostParts (const openvdb::MaskGrid& inside, const FloatGrid& u)
{
  const double h = u.transform ().voxelSize ()[0];
  const openvdb::math::Transform& fine = inside.transform ();
  auto uacc = u.getConstAccessor ();
  openvdb::tools::GridSampler<FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> at (uacc, u.transform ());
  auto outside = openvdb::MaskGrid::create ();
  outside->setTransform (fine.copy ());
  auto oacc = outside->getAccessor ();
  std::vector<Coord> far;
  for (auto it = inside.tree ().cbeginValueOn (); it; ++it)
  {
    const Coord c = it.getCoord ();
    const float v = at.wsSample (fine.indexToWorld (c));
    if (v > 0.f)
    {
      oacc.setValueOn (c);
      if (v > h)
        far.push_back (c);
    }
  }
  // A component is added only where it touches u's inside (a face neighbour with u <= 0): one
  // that does not would be a new part, and the fine winding inside of a part thinner than its
  // plane layer comes in fragments (rotor-clean at 128 cells: 4 more components, 27 bubbles).
  auto kept = openvdb::MaskGrid::create ();
  kept->setTransform (fine.copy ());
  auto kacc = kept->getAccessor ();
  openvdb::MaskGrid seen;
  auto sacc = seen.getAccessor ();
  std::vector<Coord> queue, part;
  for (const Coord& seed : far)
  {
    if (sacc.isValueOn (seed))
      continue;
    sacc.setValueOn (seed);
    queue.assign (1, seed);
    part.clear ();
    bool touches = false;
    while (!queue.empty ())
    {
      const Coord c = queue.back ();
      queue.pop_back ();
      part.push_back (c);
      for (int z = 0; z < 6; ++z)
      {
        const Coord q = c.offsetBy (kFaceOffsets[z][0], kFaceOffsets[z][1], kFaceOffsets[z][2]);
        if (oacc.isValueOn (q))
        {
          if (!sacc.isValueOn (q))
          {
            sacc.setValueOn (q);
            queue.push_back (q);
          }
        }
        else if (!touches && at.wsSample (fine.indexToWorld (q)) <= 0.f)
          touches = true;
      }
    }
    if (touches)
      for (const Coord& c : part)
        kacc.setValueOn (c);
  }
  return kept;
}

/// The region of the fine transform \a fine (voxels half the size of \a u's) around the samples
/// \a u's surface left off (see kRefineNeighbours); null when too few ask.
openvdb::MaskGrid::Ptr
refineRegion (const FloatGrid& u, const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search,
              double distance, const openvdb::math::Transform& fine, double max_cells_per_spacing, std::size_t& asking,
              double& spacing)
{
  const long n = static_cast<long> (points.size ());
  const double h = u.transform ().voxelSize ()[0];
  std::vector<int> nbrs (static_cast<std::size_t> (n) * kRefineNeighbours, -1);
  std::vector<char> far (n, 0);
  std::vector<double> nearest (n, 0.0);
  detail::parallelChunks (n, 512, [&] (long b, long e) {
    auto acc = u.getConstAccessor ();
    openvdb::tools::GridSampler<FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> at (acc, u.transform ());
    std::vector<int> idx;
    std::vector<double> sqd;
    for (long i = b; i < e; ++i)
    {
      search.knn (points[i], kRefineNeighbours, idx, sqd);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
      for (std::size_t j = 0; j < idx.size (); ++j)
      {
        mean += points[idx[j]];
        nbrs[i * kRefineNeighbours + j] = idx[j];
      }
      mean /= static_cast<double> (std::max<std::size_t> (1, idx.size ()));
      for (std::size_t j = 0; j < idx.size (); ++j)
        if (idx[j] != i)
        {
          nearest[i] = std::sqrt (sqd[j]);
          break;
        }
      auto val = [&] (double dx, double dy, double dz) {
        return static_cast<double> (at.wsSample (openvdb::Vec3d (mean.x () + dx, mean.y () + dy, mean.z () + dz)));
      };
      const double v = val (0, 0, 0);
      const Eigen::Vector3d g (val (h, 0, 0) - val (-h, 0, 0), val (0, h, 0) - val (0, -h, 0), val (0, 0, h) - val (0, 0, -h));
      far[i] = std::abs (v) / std::max (0.5 * g.norm () / h, 0.1) > distance * h;
    }
  });
  std::vector<long> asked;
  for (long i = 0; i < n; ++i)
  {
    if (!far[i])
      continue;
    int count = 0;
    for (int j = 0; j < kRefineNeighbours; ++j)
    {
      const int q = nbrs[i * kRefineNeighbours + j];
      count += q >= 0 && q != i && far[q];
    }
    if (count >= kRefineAskingNeighbours)
      asked.push_back (i);
  }
  asking = asked.size ();
  spacing = 0.0;
  if (asking < std::max (kRefineMinSamples, static_cast<std::size_t> (kRefineMinShare * n)))
    return nullptr;
  // Never finer than the asking samples' own spacing allows (their median nearest distance, times
  // max_cells_per_spacing cells): on cells much smaller than the spacing the flow pulls the
  // surface through between the samples (the corpus' thin rotor blades at twice their cells, where
  // the sampling is uniform: dozens of handles). Where the samples are denser than on average, or
  // the resolution was set coarser than the density, the finer cells are theirs.
  std::vector<double> d;
  d.reserve (asked.size ());
  for (long i : asked)
    d.push_back (nearest[i]);
  std::nth_element (d.begin (), d.begin () + d.size () / 2, d.end ());
  spacing = d[d.size () / 2];
  if (fine.voxelSize ()[0] * max_cells_per_spacing < spacing)
    return nullptr;
  auto region = openvdb::MaskGrid::create ();
  region->setTransform (fine.copy ());
  auto acc = region->getAccessor ();
  for (long i : asked)
    acc.setValueOn (fine.worldToIndexCellCentered (openvdb::Vec3d (points[i].x (), points[i].y (), points[i].z ())));
  const int margin = static_cast<int> (std::lround (kRefineMarginVoxels * h / fine.voxelSize ()[0]));
  openvdb::tools::dilateActiveValues (region->tree (), margin, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
  for (auto leaf = region->tree ().beginLeaf (); leaf; ++leaf)
    leaf->setValuesOn ();
  return region;
}


/// restore_lost_samples: the winding-number level's surface is kept after this many steps; a
/// sample is lost when the final surface passed it by more than kLostSampleVoxels finest voxels
/// on its outside; a part eroded after those steps is put back when at least kLostGroupSamples
/// lost samples lie in it or next to it. (Chosen on the corpus' rotor-sparse, whose drum rim,
/// 1.3 voxels thick, the 4 steps erode: with 1 voxel and 8 samples the share of its truth within
/// 1 % of the diagonal of the mesh rose from 0.886 to 0.919, with 0.5 and 4 to 0.934, by a
/// debugging script; the corpus-wide score is doc/TUNING.md "restore_lost_samples".)
constexpr int kLipSteps = 2;
constexpr double kLostSampleVoxels = 0.5;
constexpr std::size_t kLostGroupSamples = 4;

/** A voxel's value before restoreErodedLips wrote it. */
struct VoxelUndo
{
  openvdb::Coord c;
  float value;
  bool on;
};

/** Put back into \a u the parts of \a early (the inside voxels of the same level's surface
  * after kLipSteps steps) that the later steps eroded, where that changes no topology and
  * restores data: the 26-connected clusters of voxels inside \a early and outside \a u that
  * touch u's inside, whose adding back changes the Euler characteristic of u's inside by 0
  * (neither the plug of a hole nor a bridge the flow cut: a lip or rim eroded from its edge) and
  * that hold at least kLostGroupSamples samples u leaves outside it by more than
  * kLostSampleVoxels. Their voxels are set half a voxel inside (the vertices' projection onto the
  * data places the surface); \a undo gets what they held. Returns the samples put back. */
std::size_t
restoreErodedLips (FloatGrid& u, const openvdb::MaskGrid& early, const std::vector<Eigen::Vector3d>& points,
                   std::vector<VoxelUndo>& undo)
{
  const double h = u.voxelSize ()[0];
  const openvdb::math::Transform& xf = u.transform ();
  // Lost samples per voxel.
  std::map<openvdb::Coord, int> lost;
  {
    std::vector<char> is_lost (points.size (), 0);
    detail::parallelChunks (static_cast<long> (points.size ()), 1024, [&] (long b, long e) {
      const FloatGrid::ConstAccessor acc = u.getConstAccessor (); // (the sampler keeps a reference)
      openvdb::tools::GridSampler<FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler (acc, xf);
      for (long i = b; i < e; ++i)
        is_lost[i] = sampler.wsSample (openvdb::Vec3d (points[i].x (), points[i].y (), points[i].z ())) > kLostSampleVoxels * h;
    });
    for (std::size_t i = 0; i < points.size (); ++i)
      if (is_lost[i])
        ++lost[xf.worldToIndexCellCentered (openvdb::Vec3d (points[i].x (), points[i].y (), points[i].z ()))];
  }
  if (lost.size () == 0)
    return 0;
  FloatGrid::Accessor uacc = u.getAccessor ();
  openvdb::MaskGrid difference;
  openvdb::MaskGrid::Accessor dacc = difference.getAccessor ();
  std::vector<openvdb::Coord> seeds;
  for (auto it = early.cbeginValueOn (); it; ++it)
    if (it.isVoxelValue () && uacc.getValue (it.getCoord ()) >= 0.f)
    {
      dacc.setValueOn (it.getCoord ());
      seeds.push_back (it.getCoord ());
    }
  auto inside = [&uacc] (const openvdb::Coord& c) { return uacc.getValue (c) < 0.f; };
  std::vector<std::vector<openvdb::Coord>> clusters;
  std::vector<char> touches;
  openvdb::Int32Grid cluster_of (-1);
  openvdb::Int32Grid::Accessor cacc = cluster_of.getAccessor ();
  std::vector<openvdb::Coord> stack;
  for (const openvdb::Coord& seed : seeds)
  {
    if (!dacc.isValueOn (seed))
      continue;
    const int id = static_cast<int> (clusters.size ());
    clusters.emplace_back ();
    touches.push_back (0);
    std::vector<openvdb::Coord>& cluster = clusters.back ();
    stack.assign (1, seed);
    dacc.setValueOff (seed);
    while (!stack.empty ())
    {
      const openvdb::Coord c = stack.back ();
      stack.pop_back ();
      cluster.push_back (c);
      cacc.setValue (c, id);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            const openvdb::Coord n = c.offsetBy (dx, dy, dz);
            if (dacc.isValueOn (n))
            {
              dacc.setValueOff (n);
              stack.push_back (n);
            }
            else if (!touches[id] && inside (n))
              touches[id] = 1;
          }
    }
  }
  // A lost sample belongs to the clusters that reach its voxel or one of its 26 neighbours.
  std::vector<std::size_t> samples (clusters.size (), 0);
  std::vector<int> ids;
  for (const auto& [c, count] : lost)
  {
    ids.clear ();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
        {
          const int id = cacc.getValue (c.offsetBy (dx, dy, dz));
          if (id >= 0 && std::find (ids.begin (), ids.end (), id) == ids.end ())
            ids.push_back (id);
        }
    for (int id : ids)
      samples[id] += count;
  }
  std::vector<const std::vector<openvdb::Coord>*> kept;
  std::size_t restored = 0;
  for (std::size_t k = 0; k < clusters.size (); ++k)
  {
    if (!touches[k] || samples[k] < kLostGroupSamples)
      continue;
    const long euler = detail::eulerChangeOfAdding (clusters[k], inside);
    if (euler != 0)
      continue;
    restored += samples[k];
    kept.push_back (&clusters[k]);
  }
  // Written after every cluster was tested against u's inside as the flow left it.
  const float value = static_cast<float> (-0.5 * h);
  for (const auto* c : kept)
    for (const openvdb::Coord& v : *c)
    {
      undo.push_back ({v, uacc.getValue (v), uacc.isValueOn (v)});
      uacc.setValueOn (v, value);
    }
  return restored;
}

/// Handles of a mesh of \a components components: the sum of their genera, c - chi / 2.
long
handleCount (const IndexedMesh& mesh, std::size_t components)
{
  return static_cast<long> (components) - eulerCharacteristic (mesh) / 2;
}

/// Local refinement (refine_levels; doc/LEVEL_SET_PDE.md section 4) of the finest level's \a u,
/// whose mesh and components \a result holds: one level of cells half as large around the samples
/// that surface left off (refineRegion), the rest of the fine grid u interpolated (Dirichlet data
/// for the region's flow), meshed as one grid: no crack or T-junction at the region's edge.
/// Returns the fine grid when its mesh was kept (result's mesh, components, removed_components,
/// refined_resolution set), else null (result.refine_skipped says why when samples asked); the
/// level's statistics are appended to result.levels when it ran.
FloatGrid::Ptr
refineFinestLevel (const RbfDistance& rbf, const LevelSetPDEParameters& p, const FloatGrid& u,
                   const std::vector<Eigen::Vector3d>& oriented_normals, LevelSetPDEResult& result)
{
  const double h = u.transform ().voxelSize ()[0];
  const int fine_res = 2 * static_cast<int> (std::lround (1.0 / h));
  const std::size_t limit = memoryLimit (p.max_memory);
  if (limit > 0 && estimateLevelSetPDEBytes (rbf.points ().size (), rbf.meanSpacing (), fine_res) > static_cast<double> (limit))
  {
    result.refine_skipped = "cells half as large (" + std::to_string (fine_res) + ") do not fit the memory limit";
    return nullptr;
  }
  const auto t_refine = Clock::now ();
  LevelStatistics stats;
  stats.resolution = fine_res;
  stats.refined = true;
  const double hf = 1.0 / fine_res;
  auto fx = openvdb::math::Transform::createLinearTransform (hf);
  openvdb::MaskGrid::Ptr region = refineRegion (u, rbf.points (), rbf.search (), p.refine_distance, *fx,
                                                p.auto_resolution.max_cells_per_spacing, stats.refine_samples,
                                                stats.refine_spacing);
  if (!region)
  {
    if (stats.refine_spacing > 0.0)
    {
      std::ostringstream why;
      why << stats.refine_samples << " samples asked for cells half as large (" << fine_res << "), but they lie "
          << std::setprecision (2) << stats.refine_spacing * fine_res
          << " of those cells apart: too sparse for cells smaller than their spacing over "
          << p.auto_resolution.max_cells_per_spacing << " (auto_resolution.max_cells_per_spacing)";
      result.refine_skipped = why.str ();
    }
    return nullptr;
  }
  stats.region_voxels = region->activeVoxelCount ();
  const float bw = static_cast<float> (p.fine_band_width);
  // u interpolated (trilinear) at the fine voxels, not rebuilt through its mesh: a part thinner
  // than a fine voxel between its sampled faces (the coarse flow keeps such parts by its values)
  // has no fine voxel centre inside it, and a rebuild loses it (rotor-clean at 128 cells: 6
  // components and 64 bubbles before any fine step). The band stays the coarse one's, 2 coarse
  // voxels = 4 fine voxels each side.
  FloatGrid::Ptr uf = FloatGrid::create (u.background ());
  uf->setTransform (fx->copy ());
  uf->setGridClass (openvdb::GRID_LEVEL_SET);
  {
    openvdb::util::NullInterrupter interrupter;
    openvdb::tools::doResampleToMatch<openvdb::tools::BoxSampler> (u, *uf, interrupter);
  }
  // The winding number's inside at the fine voxels of the region, where u lost it (lostParts): a
  // part under the finest level's cells is in the surface again.
  const bool winding = !result.levels.empty () && result.levels.front ().winding_number;
  if (winding && oriented_normals.size () == rbf.points ().size ())
  {
    std::vector<Eigen::Vector3d> unit (oriented_normals.size ());
    for (std::size_t i = 0; i < unit.size (); ++i)
      unit[i] = oriented_normals[i].normalized ();
    WindingNumber wn;
    wn.build (rbf.points (), unit, WindingNumber::pointAreas (rbf.points (), rbf.search ()));
    detail::WindingInterior wi =
        detail::windingInterior (wn, rbf.points (), unit, rbf.search (), *fx, p.tag_threshold, 0, 0.0, region.get ());
    if (wi.mask)
    {
      wi.mask->tree ().voxelizeActiveTiles ();
      openvdb::MaskGrid::Ptr added = lostParts (*wi.mask, u);
      stats.added_voxels = added->activeVoxelCount ();
      if (stats.added_voxels > 0)
      {
        FloatGrid::Ptr w = openvdb::tools::topologyToLevelSet (*added, static_cast<int> (std::ceil (bw)), 0, 0, 0);
        if (w && w->activeVoxelCount () > 0)
        {
          w->setTransform (fx->copy ());
          openvdb::tools::csgUnion (*uf, *w);
        }
      }
    }
  }
  stats.start_seconds = secondsSince (t_refine);
  DistanceCache cache (rbf, fx);
  const StepSettings settings{hf, p.time_step * hf, p.epsilon, p.min_weight * hf, p.max_hole_fill * hf,
                              p.curvature_compensation};
  BandSystem sys;
  std::vector<float> x;
  auto t_phase = Clock::now ();
  Band band (*uf, sys.nbr, region.get ());
  cache.ensure (*uf, region.get ());
  stats.cache_seconds += secondsSince (t_phase);
  for (int step = 0; step < p.max_steps_fine && band.size () > 0; ++step)
  {
    solveStep (*uf, band, cache, settings, p, sys, x, stats);
    // Eroding through simple points only and growing without joining: the voxels' topology is
    // the finest level's but for the parts put back (the check on the mesh below catches what
    // marching cubes joins or splits by values).
    update (*uf, band, x, true, static_cast<float> (kKeptInsideVoxels * hf), stats.eroded_voxels, stats.kept_voxels,
            true, stats.unjoined_voxels);
    stats.steps = step + 1;
    stats.band_width = bw;
    stats.band_voxels = x.size ();
    if (stats.interface_motion < p.tolerance)
    {
      stats.converged = true;
      break;
    }
  }
  t_phase = Clock::now ();
  IndexedMesh mesh;
  meshNarrowBand (*uf, mesh);
  const std::size_t removed = removeSmallComponents (mesh, 2.0 * hf);
  result.mesh_seconds += secondsSince (t_phase);
  std::vector<int> label;
  const std::size_t components = mesh.empty () ? 0 : labelComponents (mesh, label);
  stats.seconds = secondsSince (t_refine);
  result.flow_seconds += stats.seconds;
  result.levels.push_back (stats);
  // The refinement may put parts back and close handles, never add either: a refined mesh with
  // more components or handles than the finest level's is not kept (rotor-clean at 128 cells: 1
  // -> 5 components with the start rebuilt, 1 -> 3 handles interpolated).
  const long coarse_handles = handleCount (result.mesh, result.components);
  const long fine_handles = components > 0 ? handleCount (mesh, components) : 0;
  if (mesh.empty () || components > result.components || fine_handles > coarse_handles)
  {
    std::ostringstream why;
    why << "the refined surface (" << fine_res << ") had " << components << " component(s) and " << fine_handles
        << " handle(s) against the finest level's " << result.components << " and " << coarse_handles
        << "; kept the finest level's";
    result.refine_skipped = why.str ();
    return nullptr;
  }
  result.components = components;
  result.mesh = std::move (mesh);
  result.removed_components = removed;
  result.refined_resolution = fine_res;
  return uf;
}

} // namespace

std::string
vanishedCause (double spacing, int resolution)
{
  const double cells = spacing * resolution;
  if (cells >= kSparseSpacingCells)
    return "the samples lie about " + std::to_string (static_cast<int> (std::lround (cells))) +
           " cells apart there, too sparse for cells that small; lower the resolution";
  return "the samples are dense enough for it, so the shape is the cause: an opening wider than the flow "
         "bridges, e.g. an open scan, or parts thinner than a few voxels; reconstruct an open scan with "
         "TVSpline and trim it";
}

namespace {

std::string
vanished (int resolution, bool coarsest, double spacing)
{
  std::string msg = "the surface vanished during the flow at resolution " + std::to_string (resolution);
  if (coarsest)
    msg += " (the data enclose no volume at this resolution: an open scan, holes wider than the closing "
           "radius, or parts thinner than a few voxels; raise the closing radius or the resolution, or "
           "reconstruct an open scan with TVSpline and trim it)";
  else
    msg += " (" + vanishedCause (spacing, resolution) + ")";
  return msg;
}

std::vector<int>
levelResolutions (const LevelSetPDEParameters& p)
{
  std::vector<int> res;
  for (int l = p.levels - 1; l >= 0; --l)
  {
    const int n = static_cast<int> (std::lround (p.resolution * std::pow (p.level_ratio, l)));
    if (n >= p.min_coarse_resolution || l == 0)
      res.push_back (n);
  }
  return res;
}

} // namespace

Status
validate (const LevelSetPDEParameters& p)
{
  if (p.resolution != 0 && (p.resolution < 16 || p.resolution > 1024))
    return Status::failure ("resolution must be 0 (automatic) or in [16, 1024]");
  if (Status s = validate (p.auto_resolution); !s.ok)
    return s;
  if (p.auto_resolution.min_resolution < 16 || p.auto_resolution.max_resolution < 16)
    return Status::failure ("the automatic resolution's bounds must be at least 16");
  if (p.levels < 1 || p.levels > 6)
    return Status::failure ("levels must be in [1, 6]");
  if (!(p.level_ratio >= 0.25 && p.level_ratio <= 0.9))
    return Status::failure ("level ratio must be in [0.25, 0.9]");
  if (p.min_coarse_resolution < 8 || p.min_coarse_resolution > 256)
    return Status::failure ("minimum coarse resolution must be in [8, 256]");
  if (!(p.epsilon > 0.0 && p.epsilon <= 1.0))
    return Status::failure ("epsilon must be in (0, 1]");
  if (p.rbf.k_neighbors < 4 || p.rbf.k_neighbors > 64)
    return Status::failure ("k (neighbours per RBF patch) must be in [4, 64]: each patch solves a dense system of "
                            "3 k unknowns");
  if (!(p.time_step > 0.0 && p.time_step <= 10.0))
    return Status::failure ("time step must be in (0, 10]");
  if (p.max_steps_coarse < 0 || p.max_steps_fine < 0 || p.max_steps_coarse_winding < 0)
    return Status::failure ("step limits must be >= 0");
  if (!(p.tolerance >= 0.0))
    return Status::failure ("tolerance must be >= 0");
  if (!(p.solver_tolerance >= 1e-6 && p.solver_tolerance <= 1e-1))
    return Status::failure ("solver tolerance must be in [1e-6, 1e-1] (the solver works in float)");
  if (p.solver_max_iterations < 1)
    return Status::failure ("solver iterations must be >= 1");
  if (!(p.band_width >= 2.0 && p.band_width <= 8.0 && p.fine_band_width >= 2.0 && p.fine_band_width <= 8.0 &&
        p.smoothed_band_width >= 2.0 && p.smoothed_band_width <= 8.0 && p.closing_band_width >= 2.0 &&
        p.closing_band_width <= 8.0))
    return Status::failure ("band width must be in [2, 8] voxels");
  if (p.redistance_interval < 1)
    return Status::failure ("redistance interval must be >= 1");
  if (!(p.max_hole_fill >= 1.0 && p.max_hole_fill <= 20.0))
    return Status::failure ("max hole fill must be in [1, 20] voxels");
  if (!(p.min_weight > 0.0 && p.min_weight < p.max_hole_fill))
    return Status::failure ("min weight must be in (0, max hole fill)");
  if (!(p.tag_threshold > 0.0))
    return Status::failure ("tag threshold must be > 0");
  if (p.fixed_closing_radius < -1 || p.fixed_closing_radius > 64)
    return Status::failure ("max hole size must be -1 (automatic) or a closing radius in [0, 64] coarsest voxels");
  if (p.max_closing_radius < 0 || p.max_closing_radius > 64)
    return Status::failure ("max closing radius must be in [0, 64] voxels");
  if (p.smoothing < -1 || p.smoothing > 1 || !(p.noise_ratio > 0.0) || !(p.smoothing_radius > 0.0))
    return Status::failure ("smoothing must be -1, 0 or 1 with positive noise ratio and radius");
  if (!(p.closing_band_factor >= 0.0))
    return Status::failure ("closing band factor must be >= 0");
  if (!(p.smoothed_regularization >= 0.0))
    return Status::failure ("smoothed regularization must be >= 0");
  if (p.projection_iterations < 0 || !(p.max_projection >= 0.0))
    return Status::failure ("projection settings must be >= 0");
  if (p.data_projection < -1 || p.data_projection > 1)
    return Status::failure ("data projection must be -1 (automatic), 0 or 1");
  if (!(p.fairing_distance >= 1.0 && p.fairing_distance <= 100.0))
    return Status::failure ("fairing distance must be in [1, 100]");
  if (!(p.max_thin_raise >= 0.0 && p.max_thin_raise <= 4.0))
    return Status::failure ("max thin raise must be in [0, 4]");
  if (p.refine_levels < 0 || p.refine_levels > 1)
    return Status::failure ("refine levels must be 0 or 1");
  if (!(p.refine_distance >= 0.25 && p.refine_distance <= 8.0))
    return Status::failure ("refine distance must be in [0.25, 8] voxels");
  return Status::success ();
}

namespace {

/** One run of the level schedule of \a p (solveLevelSetPDE adds the fall-back of a finer level). */
Status
solveLevels (const RbfDistance& rbf, const LevelSetPDEParameters& p, LevelSetPDEResult& result,
             const ProgressCallback& progress, const std::vector<Eigen::Vector3d>& oriented_normals,
             FloatGrid::Ptr* final_grid = nullptr, const detail::WindingInterior* start = nullptr,
             bool grid_only = false, std::shared_ptr<DistanceCache> start_cache = nullptr,
             int raise_limit = 0)
{
  openvdb::initialize ();
  result.vanished_resolution = 0;
  result.clamped_resolution = 0;
  result.refused_winding_decisive = 0.0;
  result.winding_forced = false;
  result.raised_resolution = 0;
  result.refined_resolution = 0;
  result.refine_skipped.clear ();
  result.levels.clear ();
  result.mesh.clear ();
  result.cancelled = false;
  result.removed_components = 0;
  result.initial_components = 0;
  result.initial_euler = 0;
  result.components = 0;
  result.coarse_retry = false;
  result.simple_retry = false;
  result.restored_walls = 0;
  result.restored_wall_voxels = 0;
  result.restored_lost_samples = 0;
  result.faired_vertices = 0;
  result.fairing_seconds = 0.0;
  if (Status s = validate (p); !s.ok)
    return s;

  std::vector<int> res = levelResolutions (p);
  auto report = [&] (double fraction, const std::string& phase) {
    if (progress && !progress (std::clamp (fraction, 0.0, 1.0), phase))
    {
      result.cancelled = true;
      return false;
    }
    return true;
  };

  const auto t_flow = Clock::now ();
  // Inside/outside by the winding number of the oriented samples (only when every sample has a
  // usable normal: a partial set would leave holes in the dipole sheet), on the voxels of the
  // finest level (winding_finest: then that level alone runs) or of the coarsest.
  // (A rerun of the same schedule, \a start given, reuses the first run's.)
  detail::WindingInterior winding_interior;
  double winding_seconds = 0.0;
  if (start)
  {
    winding_interior = *start;
    // On the start's own voxels (a raised resolution's, raise_limit).
    if (winding_interior.mask && p.winding_finest)
      res = {static_cast<int> (std::lround (1.0 / winding_interior.mask->voxelSize ()[0]))};
  }
  else if (p.winding_decisive <= 1.0 && p.fixed_closing_radius < 0 && !oriented_normals.empty () &&
      oriented_normals.size () == rbf.points ().size ())
  {
    const auto t_winding = Clock::now ();
    std::vector<Eigen::Vector3d> unit (oriented_normals.size ());
    bool complete = true;
    for (std::size_t i = 0; i < unit.size () && complete; ++i)
    {
      const double len = oriented_normals[i].norm ();
      complete = len > 1e-12 && std::isfinite (len);
      if (complete)
        unit[i] = oriented_normals[i] / len;
    }
    if (complete)
    {
      WindingNumber winding;
      winding.build (rbf.points (), unit, WindingNumber::pointAreas (rbf.points (), rbf.search ()));
      const int tag_res = p.winding_finest ? res.back () : res.front ();
      const int pad = static_cast<int> (std::ceil (p.tag_threshold)) + static_cast<int> (std::ceil (p.band_width)) + 3;
      auto xform = openvdb::math::Transform::createLinearTransform (1.0 / tag_res);
      winding_interior = detail::windingInterior (winding, rbf.points (), unit, rbf.search (), *xform, p.tag_threshold, pad,
                                                  p.winding_decisive);
      // Decisive, but no volume beyond the layer the planes decide (3 voxels): the parts are
      // thinner than about 6 cells of this grid, not open or wrongly oriented (turbine-sparse at
      // 88 cells, then lost by the tagging start). Finer cells see their inside: up to
      // raise_limit (an automatic resolution's bound), at most kRaiseAttempts grids.
      if (p.winding_finest && raise_limit > tag_res && !winding_interior.mask &&
          winding_interior.decisive >= p.winding_decisive && !winding_interior.encloses)
      {
        int r = tag_res;
        for (int attempt = 0; attempt < kRaiseAttempts && !winding_interior.mask; ++attempt)
        {
          r = std::max (r + 8, static_cast<int> (std::lround (r * kRaiseFactor / 8.0)) * 8);
          if (r > raise_limit)
            break;
          const auto finer = openvdb::math::Transform::createLinearTransform (1.0 / r);
          detail::WindingInterior w = detail::windingInterior (winding, rbf.points (), unit, rbf.search (), *finer,
                                                               p.tag_threshold, pad, p.winding_decisive);
          if (w.mask)
          {
            winding_interior = std::move (w);
            result.raised_resolution = r;
            res = {r};
          }
        }
      }
      if (winding_interior.mask && p.winding_finest)
        res = {res.back ()};
      if (!winding_interior.mask) // refused (> 0 marks it, even when nothing was decisive)
        result.refused_winding_decisive = std::max (winding_interior.decisive, 1e-9);
    }
    winding_seconds = secondsSince (t_winding);
  }
  // Progress weight of a level ~ its band size ~ resolution^2.
  std::vector<double> weight (res.size ());
  double wsum = 0.0;
  for (std::size_t l = 0; l < res.size (); ++l)
    wsum += (weight[l] = static_cast<double> (res[l]) * res[l]);
  double done = 0.0;

  FloatGrid::Ptr u;
  openvdb::MaskGrid::Ptr early; // restore_lost_samples: inside the finest winding-number level after kLipSteps steps
  std::shared_ptr<DistanceCache> last_cache; // the last level's
  float final_bw = static_cast<float> (p.band_width); // the finest level's base band, for the field
  for (std::size_t l = 0; l < res.size (); ++l)
  {
    const auto t_level = Clock::now ();
    LevelStatistics stats;
    stats.resolution = res[l];
    const double h = 1.0 / res[l];
    auto xform = openvdb::math::Transform::createLinearTransform (h);
    const std::string phase = "flow " + std::to_string (res[l]);
    // This level's band half width; the coarsest's depends on its start (below) and may widen
    // for a large closing.
    float base_bw = static_cast<float> (l == 0 ? p.band_width : p.fine_band_width);
    float bw = base_bw;
    if (!report (done / wsum * 0.9, phase))
      return Status::failure ("cancelled");

    if (l == 0)
    {
      stats.start_seconds = winding_seconds;
      stats.winding_decisive = winding_interior.decisive;
      openvdb::MaskGrid::Ptr mask;
      if (winding_interior.mask)
      {
        mask = winding_interior.mask;
        stats.winding_number = true;
        stats.closing_radius = 0;
      }
      else
        mask = detail::tagInterior (rbf, p, xform, stats.closing_radius);
      if (mask->activeVoxelCount () == 0)
        return Status::failure ("the tagging initialisation found no interior");
      // The winding number's start lies within a few voxels of the data: band_width. The
      // closing leaves the initial surface up to R voxels from the data (over the holes and the
      // concavities it bridged): at least closing_band_width, wider with R, so that it travels
      // that far in the same steps.
      if (!stats.winding_number)
      {
        base_bw = static_cast<float> (p.closing_band_width);
        bw = static_cast<float> (std::clamp (p.closing_band_factor * stats.closing_radius, p.closing_band_width, 8.0));
      }
      u = openvdb::tools::topologyToLevelSet (*mask, static_cast<int> (std::ceil (bw)), 0, 0, 0);
      if (u && u->activeVoxelCount () > 0)
      {
        // Components of the initial surface (coarse, cheap): the flow must not add any.
        // Pockets a few voxels across (the shell encloses some in concave corners) are not parts:
        // the flow removes them.
        IndexedMesh initial;
        meshNarrowBand (*u, initial);
        const auto [parts, chi] = componentsAndEulerWithoutSmall (initial, kInitialPartVoxels * h);
        result.initial_components = parts;
        result.initial_euler = chi;
      }
    }
    else
      u = openvdb::tools::levelSetRebuild (*u, 0.f, bw, bw, xform.get ());
    if (!u || u->activeVoxelCount () == 0)
    {
      result.vanished_resolution = res[l];
      return Status::failure (vanished (res[l], l == 0, rbf.meanSpacing ()));
    }
    stats.start_seconds += secondsSince (t_level);

    // (A rerun on the same single level reuses the first run's distances: they depend on the
    // voxel only.)
    if (!(l == 0 && res.size () == 1 && start_cache && start_cache->voxelSize () == h))
      start_cache = std::make_shared<DistanceCache> (rbf, xform);
    last_cache = start_cache;
    DistanceCache& cache = *start_cache;
    const StepSettings settings{h, p.time_step * h, p.epsilon, p.min_weight * h, p.max_hole_fill * h,
                                p.curvature_compensation};
    // A winding-number start lies within tag_threshold of the data (no closing to travel back
    // from): that level takes max_steps_coarse_winding steps, whether finer levels follow or it
    // is the finest itself (winding_finest).
    const int max_steps = l > 0                 ? p.max_steps_fine
                          : stats.winding_number ? std::min (p.max_steps_coarse, p.max_steps_coarse_winding)
                                                  : p.max_steps_coarse;
    std::unique_ptr<Band> band;
    BandSystem sys;
    std::vector<float> x;
    for (int step = 0; step < max_steps; ++step)
    {
      auto t_phase = Clock::now ();
      if (!band)
      {
        band = std::make_unique<Band> (*u, sys.nbr);
        cache.ensure (*u);
      }
      stats.cache_seconds += secondsSince (t_phase);
      solveStep (*u, *band, cache, settings, p, sys, x, stats);
      // The winding number's start already holds the shape's thin parts and handles near the data:
      // that level's flow may not erode through them. (A closing's start lies up to R voxels
      // out and the flow must travel through everything to the data.)
      update (*u, *band, x, p.simple_erosion && l == 0 && stats.winding_number, static_cast<float> (kKeptInsideVoxels * h),
              stats.eroded_voxels, stats.kept_voxels, p.grow_without_joining && l == 0 && stats.winding_number,
              stats.unjoined_voxels);
      stats.steps = step + 1;
      if (p.restore_lost_samples && l + 1 == res.size () && stats.winding_number && step + 1 == kLipSteps && max_steps > kLipSteps)
      {
        early = openvdb::MaskGrid::create (false);
        early->setTransform (u->transform ().copy ());
        openvdb::MaskGrid::Accessor mask = early->getAccessor ();
        for (auto it = u->cbeginValueOn (); it; ++it)
          if (it.isVoxelValue () && *it < 0.f)
            mask.setValueOn (it.getCoord ());
      }
      stats.band_width = bw;
      stats.band_voxels = x.size ();
      if ((step + 1) % p.redistance_interval == 0 && step + 1 < max_steps)
      {
        t_phase = Clock::now ();
        if (bw > base_bw)
          // A band widened for a large closing: the surface still travels far, re-distance exactly.
          u = openvdb::tools::levelSetRebuild (*u, 0.f, bw, bw);
        else
        {
          // Otherwise the surface is near its place: OpenVDB's tracker re-normalises and trims
          // the band in place, at a tenth of the cost of a rebuild through a mesh.
          openvdb::tools::LevelSetTracker<FloatGrid> tracker (*u);
          tracker.track ();
        }
        stats.redistance_seconds += secondsSince (t_phase);
        if (!u || u->activeVoxelCount () == 0)
        {
          result.vanished_resolution = res[l];
          return Status::failure (vanished (res[l], l == 0, rbf.meanSpacing ()));
        }
        band.reset ();
      }
      if (!report ((done + weight[l] * (step + 1) / std::max (1, max_steps)) / wsum * 0.9, phase))
        return Status::failure ("cancelled");
      if (stats.interface_motion < p.tolerance)
      {
        stats.converged = true;
        break;
      }
    }
    if (stats.steps > 0)
    {
      auto t_phase = Clock::now ();
      if (!band)
      {
        band = std::make_unique<Band> (*u, sys.nbr);
        cache.ensure (*u);
      }
      stats.cache_seconds += secondsSince (t_phase);
      t_phase = Clock::now ();
      stats.energy.push_back (assemble (*u, *band, cache, settings, sys, x));
      stats.assemble_seconds += secondsSince (t_phase);
    }
    done += weight[l];
    final_bw = base_bw;
    stats.seconds = secondsSince (t_level) + (l == 0 ? winding_seconds : 0.0);
    result.levels.push_back (stats);
  }
  result.flow_seconds = secondsSince (t_flow);
  if (final_grid)
    *final_grid = u;
  if (grid_only)
    return Status::success ();

  if (!report (0.9, "mesh"))
    return Status::failure ("cancelled");
  const auto t_mesh = Clock::now ();
  meshNarrowBand (*u, result.mesh);
  // Bubbles smaller than the grid can resolve (two voxels across) are artefacts of the flow, not
  // parts of the shape: a thin part that pinches off leaves a few triangles behind.
  result.removed_components = removeSmallComponents (result.mesh, 2.0 / res.back ());
  result.mesh_seconds = secondsSince (t_mesh);
  if (result.mesh.empty ())
  {
    // The flow kept a band but no surface in it (or only bubbles): the surface vanished too, and
    // a coarser finest level may hold it (solveLevelSetPDE).
    result.vanished_resolution = res.back ();
    return Status::failure (vanished (res.back (), res.size () == 1, rbf.meanSpacing ()));
  }
  {
    std::vector<int> label;
    result.components = labelComponents (result.mesh, label);
  }
  const bool winding = !result.levels.empty () && result.levels.front ().winding_number;
  const bool may_retry_simple = winding && p.simple_erosion_retry && !p.simple_erosion;
  const long start_handles = static_cast<long> (result.initial_components) - result.initial_euler / 2;
  // (One more pass over the mesh, only where the retry below may run.)
  const long flow_handles = may_retry_simple ? handleCount (result.mesh, result.components) : 0;
  const bool split = winding && result.components > result.initial_components;
  // Free erosion of the winding number's start may cut handles (that is how the start's spurious
  // bridges go), but a flow that split the surface (a thin part pinched off: the rotor's drum
  // wall) or, with no fewer parts, left it more handles than its start had (a hole punched
  // through a thin wall: the coupling's) broke what the start held. Run that level again eroding
  // through simple points only, and keep it if it has fewer components, or as many and fewer
  // handles. (Only then: with every run so, the spurious bridges of a start stay too.)
  const bool tunnelled = may_retry_simple && result.components <= result.initial_components && flow_handles > start_handles;
  // A free flow that cut handles of its start either removed the start's spurious bridges (no
  // data on them) or cut handles the samples show, whose samples it left off the surface; and it
  // may have punched a thin wall as well, so that the count alone does not show it.
  const bool cut = may_retry_simple && !split && result.components <= result.initial_components && flow_handles < start_handles;
  const double cover = kCoverageVoxels / res.back ();
  const double free_coverage = cut && p.simple_erosion_on_lost_data ? sampleCoverage (rbf.points (), result.mesh.vertices, cover) : 1.0;
  const bool lost_data = cut && p.simple_erosion_on_lost_data && free_coverage < 1.0 - kLostDataGain;
  if (may_retry_simple && (split || tunnelled || (cut && (lost_data || p.restore_punched_walls))))
  {
    LevelSetPDEParameters simple = p;
    simple.simple_erosion = true;
    LevelSetPDEResult alt;
    FloatGrid::Ptr simple_u;
    ProgressCallback tail;
    if (progress)
      tail = [&progress] (double f, const std::string& phase) { return progress (0.9 + 0.05 * f, "simple erosion: " + phase); };
    // Only the grid when no more than the walls can come of it.
    const bool grid_only = cut && !lost_data;
    const Status s = solveLevels (rbf, simple, alt, tail, oriented_normals, &simple_u, &winding_interior, grid_only, last_cache);
    if (alt.cancelled)
    {
      result.cancelled = true;
      return Status::failure ("cancelled");
    }
    const bool alt_ok = s.ok && !grid_only && alt.components <= result.components;
    const long alt_handles = alt_ok ? handleCount (alt.mesh, alt.components) : 0;
    auto keepAlt = [&] () {
      alt.flow_seconds += result.flow_seconds; // the time of both runs
      alt.simple_retry = true;
      result = std::move (alt);
      return s;
    };
    // On exact data (simple_erosion_on_lost_data), a flow that cut handles and lost samples: the
    // run through simple points is kept if it passes by kLostDataGain more of them.
    if (lost_data && alt_ok && sampleCoverage (rbf.points (), alt.mesh.vertices, cover) >= free_coverage + kLostDataGain)
      return keepAlt ();
    // The free flow's result with the holes it punched through thin walls put back: the free
    // flow's cuts of spurious bridges stay, which the simple run keeps.
    bool walls_kept = false;
    if (p.restore_punched_walls && simple_u && !split && (tunnelled || cut))
    {
      FloatGrid::Ptr merged = u->deepCopy ();
      const detail::RestoredWalls rw = detail::restorePunchedWalls (
          *merged, *simple_u,
          [&rbf] (const openvdb::Vec3d& x) { return rbf.distance (Eigen::Vector3d (x.x (), x.y (), x.z ())); },
          kPunchedWallVoxels / res.back ());
      if (rw.plugs > 0)
      {
        IndexedMesh mesh;
        meshNarrowBand (*merged, mesh);
        const std::size_t removed = removeSmallComponents (mesh, 2.0 / res.back ());
        std::vector<int> label;
        const std::size_t components = mesh.empty () ? 0 : labelComponents (mesh, label);
        const long merged_handles = components > 0 ? handleCount (mesh, components) : 0;
        if (components > 0 && components <= result.components && merged_handles < flow_handles &&
            (!tunnelled || !alt_ok || (components <= alt.components && merged_handles <= alt_handles)))
        {
          result.mesh = std::move (mesh);
          result.components = components;
          result.removed_components = removed;
          result.restored_walls = rw.plugs;
          result.restored_wall_voxels = rw.voxels;
          result.flow_seconds += alt.flow_seconds;
          u = merged;
          walls_kept = true;
        }
      }
    }
    if (!walls_kept && (split || tunnelled) && alt_ok &&
        (alt.components < result.components || alt_handles < flow_handles))
      return keepAlt ();
  }
  // The finest-level start keeps handles and gaps a few voxels wide, but where the flow on that
  // one level splits the surface (a thin part of sparse data pinched off, a bubble of the start)
  // the coarse start - a coarser level first, whose surface is thicker - keeps parts whole more
  // often: run it and keep whichever result has fewer components. (Only on a split: separate
  // parts a few voxels apart - the initial surface has them already - the coarse start fuses.)
  if (split && p.winding_finest && levelResolutions (p).size () > 1)
  {
    LevelSetPDEParameters coarse = p;
    coarse.winding_finest = false;
    LevelSetPDEResult alt;
    ProgressCallback tail;
    if (progress)
      tail = [&progress] (double f, const std::string& phase) { return progress (0.9 + 0.09 * f, "retry: " + phase); };
    const Status s = solveLevelSetPDE (rbf, coarse, alt, tail, oriented_normals);
    if (alt.cancelled)
    {
      result.cancelled = true;
      return Status::failure ("cancelled");
    }
    if (s.ok && alt.components < result.components)
    {
      alt.flow_seconds += result.flow_seconds; // the time of both runs
      alt.coarse_retry = true;
      result = std::move (alt);
      return s;
    }
  }

  // Parts the winding-number level's later steps eroded from a thin lip or rim (its edge: no
  // topology changes, so no retry above restores them), where samples are left off the surface,
  // are put back where that level's inside was after kLipSteps steps; kept when the mesh has no
  // more components and no more handles (doc/LEVEL_SET_PDE.md section 7 item 8).
  if (p.restore_lost_samples && early && early->transform () == u->transform ())
  {
    const auto t_lost = Clock::now ();
    std::vector<VoxelUndo> undo;
    const std::size_t put = restoreErodedLips (*u, *early, rbf.points (), undo);
    early.reset ();
    if (put > 0)
    {
      // (The old mesh is rebuilt from the grid put back when the new one is refused, instead of
      // holding both.)
      const long chi = eulerCharacteristic (result.mesh);
      result.mesh.clear ();
      meshNarrowBand (*u, result.mesh);
      const std::size_t small = removeSmallComponents (result.mesh, 2.0 / res.back ());
      std::vector<int> label;
      const std::size_t components = result.mesh.empty () ? 0 : labelComponents (result.mesh, label);
      if (components > 0 && components <= result.components && eulerCharacteristic (result.mesh) >= chi)
      {
        result.components = components;
        result.removed_components = small;
        result.restored_lost_samples = put;
      }
      else
      {
        FloatGrid::Accessor acc = u->getAccessor ();
        for (auto it = undo.rbegin (); it != undo.rend (); ++it)
          it->on ? acc.setValueOn (it->c, it->value) : acc.setValueOff (it->c, it->value);
        result.mesh.clear ();
        meshNarrowBand (*u, result.mesh);
        removeSmallComponents (result.mesh, 2.0 / res.back ());
      }
    }
    result.mesh_seconds += secondsSince (t_lost);
  }
  early.reset ();

  // Local refinement (refine_levels; doc/LEVEL_SET_PDE.md section 4).
  if (p.refine_levels > 0)
  {
    if (!report (0.9, "refine " + std::to_string (2 * res.back ())))
      return Status::failure ("cancelled");
    if (FloatGrid::Ptr fine = refineFinestLevel (rbf, p, *u, oriented_normals, result))
    {
      u = fine;
      res.push_back (result.refined_resolution);
      final_bw = static_cast<float> (p.fine_band_width);
    }
  }

  if (p.project_vertices && p.projection_iterations > 0)
  {
    if (!report (0.95, "project"))
      return Status::failure ("cancelled");
    const auto t_proj = Clock::now ();
    const double h = 1.0 / res.back ();
    std::vector<RbfSample> samples;
    std::vector<Eigen::Vector3d> at;
    std::vector<long> which;
    // A vertex whose last Newton step was under kConvergedStepVoxels is done: the next step would
    // be of the order of its square (times the curvature, in voxels), below a thousandth of a voxel.
    std::vector<char> converged (result.mesh.vertices.size (), 0);
    // Vertices without data support (holes) stay where the flow put them; large jumps mean the
    // Newton iteration left the patch: clamped.
    projectVertices (result.mesh.vertices, p.projection_iterations, p.max_projection * h,
                     ProjectionOvershoot::clamp_and_stop,
                     [&] (const std::vector<Eigen::Vector3d>& v, std::vector<char>& active, std::vector<Eigen::Vector3d>& step) {
                       at.clear ();
                       which.clear ();
                       for (std::size_t i = 0; i < v.size (); ++i)
                       {
                         if (converged[i])
                           active[i] = 0;
                         if (active[i])
                         {
                           which.push_back (static_cast<long> (i));
                           at.push_back (v[i]);
                         }
                       }
                       rbf.evaluateBatch (at, {}, false, kBatchBlockVoxels * h, samples);
                       detail::parallelFor (static_cast<long> (which.size ()), [&] (long j) {
                         const long i = which[j];
                         if (!samples[j].supported)
                           active[i] = 0;
                         else
                         {
                           step[i] = samples[j].projection_step;
                           converged[i] = step[i].norm () < kConvergedStepVoxels * h;
                         }
                       });
                     });
    result.projection_seconds = secondsSince (t_proj);
  }
  if (p.project_vertices && p.data_projection != 0)
  {
    // The samples' own surface (doc/LEVEL_SET_PDE.md section 6): the samples' normals taken on
    // the side of the mesh's (area-weighted) vertex normals.
    const auto t_data = Clock::now ();
    const std::vector<Eigen::Vector3d>& v = result.mesh.vertices;
    std::vector<Eigen::Vector3d> reference (v.size (), Eigen::Vector3d::Zero ());
    for (const auto& t : result.mesh.triangles)
    {
      const Eigen::Vector3d a = v[t[1]] - v[t[0]], b = v[t[2]] - v[t[0]];
      const Eigen::Vector3d n (a.y () * b.z () - a.z () * b.y (), a.z () * b.x () - a.x () * b.z (),
                               a.x () * b.y () - a.y () * b.x ());
      for (int c = 0; c < 3; ++c)
        reference[t[c]] += n;
    }
    std::vector<Eigen::Vector3d> normals (rbf.points ().size ());
    for (std::size_t i = 0; i < normals.size (); ++i)
      normals[i] = rbf.normal (i);
    const double h = 1.0 / res.back ();
    SampleProjectionParameters q;
    q.support = std::max (kDataProjectionSupport * nearestSpacing (rbf.points (), rbf.search ()), h);
    q.limit = h;
    result.data_projected_vertices = projectOntoSamples (result.mesh.vertices, reference, rbf.points (), normals, rbf.search (), q);
    result.data_projection_seconds = secondsSince (t_data);
  }
  if (p.fair_unsupported)
  {
    if (!report (0.97, "fair"))
      return Status::failure ("cancelled");
    const auto t_fair = Clock::now ();
    const std::vector<Eigen::Vector3d>& points = rbf.points ();
    const NeighborSearch& search = rbf.search ();
    const double spacing = nearestSpacing (points, search);
    const double far2 = std::pow (p.fairing_distance * std::max (1.0 / res.back (), spacing), 2);
    const std::vector<Eigen::Vector3d>& v = result.mesh.vertices;
    std::vector<char> movable (v.size (), 0);
    detail::parallelChunks (static_cast<long> (v.size ()), 1024, [&] (long b, long e) {
      std::vector<int> idx;
      std::vector<double> sqd;
      for (long i = b; i < e; ++i)
      {
        search.knn (v[i], 1, idx, sqd);
        movable[i] = !sqd.empty () && sqd[0] > far2;
      }
    });
    if (Status s = fairVertices (result.mesh, movable, result.faired_vertices); !s.ok)
      return s;
    result.fairing_seconds = secondsSince (t_fair);
  }
  // The field users query is the signed distance to the final (projected) mesh, so that its zero
  // set is the surface returned; it is built at the first query.
  result.field = ImplicitField::fromMesh (result.mesh, u->transform ().copy (), final_bw, Frame{});
  report (1.0, "done");
  return Status::success ();
}

/** The run at a given resolution (p.resolution > 0) with its fall-backs. */
Status
solveAtResolution (const RbfDistance& rbf, const LevelSetPDEParameters& p, LevelSetPDEResult& result,
                   const ProgressCallback& progress, const std::vector<Eigen::Vector3d>& oriented_normals,
                   int raise_limit)
{
  const Status s = solveLevels (rbf, p, result, progress, oriented_normals, nullptr, nullptr, false, nullptr, raise_limit);
  if (s.ok || result.cancelled || result.vanished_resolution == 0)
    return s;
  // The normals' winding number was refused as not decisive and the other start lost the
  // surface: an open scan (w ~ 1/2 over the opening, so less of the volume is decisive) rather
  // than normals oriented at random, whose winding number encloses nothing to flow from. Run
  // from the winding number all the same; the caller warns.
  if (result.refused_winding_decisive > 0.0 && p.force_undecisive_winding)
  {
    LevelSetPDEParameters any = p;
    any.winding_decisive = 0.0;
    const double refused = result.refused_winding_decisive;
    ProgressCallback forced;
    if (progress)
      forced = [&progress] (double f, const std::string& phase) { return progress (0.9 + 0.05 * f, "winding: " + phase); };
    LevelSetPDEResult alt;
    const Status t = solveLevels (rbf, any, alt, forced, oriented_normals);
    if (t.ok)
    {
      result = std::move (alt);
      result.refused_winding_decisive = refused;
      result.winding_forced = true;
      return t;
    }
    if (alt.cancelled)
    {
      result.cancelled = true;
      return t;
    }
  }
  // The surface vanished on a finer level after a coarser one held it (issue 11: 200 samples of
  // a sphere at resolution 256; 128 works): cells far smaller than the spacing let the flow pull
  // the surface through the gaps between the samples. Run again with the last level that held
  // it as the finest (again with coarser levels below), and say so, instead of returning nothing.
  const std::vector<int> res = levelResolutions (p);
  const auto at = std::find (res.begin (), res.end (), result.vanished_resolution);
  if (at == res.end () || at == res.begin ())
    return s;
  const int vanished_at = result.vanished_resolution;
  ProgressCallback tail;
  double shown = 0.9; // monotone over the attempts
  if (progress)
    tail = [&progress, &shown] (double f, const std::string& phase) {
      shown = std::max (shown, 0.9 + 0.09 * f);
      return progress (shown, "clamped: " + phase);
    };
  // Finest resolutions from the last level that held the surface down by the level ratio, each
  // with the same levels below it (one level alone at that resolution does not hold it either);
  // the first that gives a surface is kept.
  // At most kClampAttempts (a level ratio of 0.9 from 1024 would give 40; each attempt is a run).
  constexpr int kClampAttempts = 4;
  LevelSetPDEParameters clamped = p;
  int attempts = 0;
  for (int r = *(at - 1); r >= 16 && attempts < kClampAttempts; r = static_cast<int> (std::lround (r * p.level_ratio)), ++attempts)
  {
    clamped.resolution = r;
    if (!validate (clamped).ok)
      break;
    const Status t = solveLevels (rbf, clamped, result, tail, oriented_normals);
    if (t.ok)
    {
      result.vanished_resolution = vanished_at;
      result.clamped_resolution = r;
      return t;
    }
    if (result.cancelled)
      return t;
  }
  result = LevelSetPDEResult ();
  result.vanished_resolution = vanished_at;
  return s;
}

} // namespace

Status
solveLevelSetPDE (const RbfDistance& rbf, const LevelSetPDEParameters& params, LevelSetPDEResult& result,
                  const ProgressCallback& progress, const std::vector<Eigen::Vector3d>& oriented_normals)
{
  if (Status s = validate (params); !s.ok)
    return s;
  LevelSetPDEParameters p = params;
  ResolutionChoice choice;
  if (p.resolution == 0)
  {
    // The samples decide the finest cell; the RBF's normals (given, or PCA) give the normal lines
    // along which thin parts and gaps are measured.
    const std::vector<Eigen::Vector3d>& points = rbf.points ();
    std::vector<Eigen::Vector3d> normals (points.size ());
    for (std::size_t i = 0; i < points.size (); ++i)
      normals[i] = rbf.normal (i);
    const auto t_choice = Clock::now ();
    choice = chooseResolution (points, normals, rbf.search (), p.auto_resolution);
    choice.seconds = secondsSince (t_choice);
    p.resolution = std::max (16, choice.resolution);
  }
  // The memory the run will add, known before the flow: refused above the limit, with the
  // resolution that would fit, instead of being killed by the system.
  const std::size_t n = rbf.points ().size ();
  const double spacing = choice.resolution > 0 ? choice.spacing : nearestSpacing (rbf.points (), rbf.search ());
  const double estimate = estimateLevelSetPDEBytes (n, spacing, p.resolution);
  const std::size_t limit = memoryLimit (p.max_memory);
  if (limit > 0 && estimate > static_cast<double> (limit))
  {
    int fit = 0;
    for (int r = (p.resolution - 1) / 8 * 8; r >= 16 && fit == 0; r -= 8)
      if (estimateLevelSetPDEBytes (n, spacing, r) <= static_cast<double> (limit))
        fit = r;
    result = LevelSetPDEResult ();
    result.resolution_choice = choice;
    result.estimated_bytes = estimate;
    result.memory_limit = static_cast<double> (limit);
    return Status::failure (memoryRefusal (estimate, p.resolution, limit, p.max_memory > 0, fit,
                                           fit > 0 ? estimateLevelSetPDEBytes (n, spacing, fit) : 0.0));
  }
  // An automatic resolution may be raised for parts thinner than the winding number's plane
  // layer (raised_resolution), as far as max_thin_raise, the rule's maximum and the memory allow.
  int raise_limit = 0;
  if (choice.resolution > 0 && p.max_thin_raise > 1.0)
  {
    raise_limit = std::min (static_cast<int> (p.resolution * p.max_thin_raise), p.auto_resolution.max_resolution);
    while (raise_limit > p.resolution && limit > 0 && estimateLevelSetPDEBytes (n, spacing, raise_limit) > static_cast<double> (limit))
      raise_limit -= 8;
  }
  const Status s = solveAtResolution (rbf, p, result, progress, oriented_normals, raise_limit);
  result.resolution_choice = choice;
  result.resolution = result.clamped_resolution > 0 ? result.clamped_resolution
                      : !s.ok                      ? 0
                      : result.raised_resolution > 0 ? result.raised_resolution
                                                     : p.resolution;
  result.estimated_bytes = result.refined_resolution > 0 ? estimateLevelSetPDEBytes (n, spacing, result.refined_resolution)
                           : result.raised_resolution > 0 ? estimateLevelSetPDEBytes (n, spacing, result.raised_resolution)
                                                          : estimate;
  result.memory_limit = static_cast<double> (limit);
  return s;
}

double
estimateLevelSetPDEBytes (std::size_t points, double spacing, int resolution)
{
  const double cells = spacing * resolution;
  const double surface_cells = 4.0 * static_cast<double> (points) * cells * cells;
  return kLevelSetBaseBytes + kLevelSetBytesPerPoint * static_cast<double> (points) +
         kLevelSetBytesPerSurfaceCell * surface_cells;
}

} // namespace numerics
} // namespace pcl_ext
