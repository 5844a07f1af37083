// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/geometry/point_statistics.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/geometry/point_index.h>
#include <pcl_ext/surface/reconstruction_common.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/mls_smoothing.h>
#include <pcl_ext/surface/normal_orientation.h>
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <iomanip>
#include <sstream>

#include <algorithm>
#include <chrono>

template <typename PointT>
pcl::LevelSetPDE<PointT>::LevelSetPDE ()
{
  // The tree is (re)built in run() once the input is validated, on the finite points only.
  this->check_tree_ = false;
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::fail (const std::string& message)
{
  pcl_ext::detail::reportError (getClassName (), message, last_error_);
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::warn (const std::string& message)
{
  pcl_ext::detail::reportWarning (getClassName (), message, last_warnings_);
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::reconstruct (pcl::PolygonMesh& output)
{
  result_ = pcl_ext::numerics::LevelSetPDEResult ();
  last_error_.clear ();
  last_warnings_.clear ();
  smoothed_ = false;
  noise_ = pcl_ext::numerics::NoiseEstimate ();
  pcl_ext::detail::guardedReconstruct (input_, getClassName (), last_error_, output, [this] (pcl::PolygonMesh& out) {
    SurfaceReconstruction<PointT>::reconstruct (out);
  });
}

template <typename PointT> bool
pcl::LevelSetPDE<PointT>::run (pcl_ext::numerics::IndexedMesh& mesh, pcl_ext::numerics::Frame& frame)
{
  const auto t0 = std::chrono::steady_clock::now ();
  attribute_cell_ = 0.0;
  if (pcl_ext::numerics::Status s = pcl_ext::numerics::validate (params_); !s.ok)
  {
    fail (s.message);
    return false;
  }
  pcl_ext::detail::PreparedInput in;
  pcl_ext::detail::prepareInput (*input_, *indices_, use_normals_, in, params_.remove_outliers);
  attribute_indices_ = in.original;
  if (pcl_ext::numerics::Status s = pcl_ext::detail::checkGeometry (in, 10); !s.ok)
  {
    fail (s.message);
    return false;
  }
  pcl_ext::detail::reportInputWarnings (getClassName (), in, indices_->size (), last_warnings_);
  // The methods' neighbour queries: a kd-tree on the prepared points (point_index.h); a tree given
  // with setSearchMethod is not used (PCL's interface; the MLS smoothing builds its own).
  const pcl_ext::numerics::PointIndex search (in.points);
  if (!in.normals.empty ())
  {
    // Normals of random signs would make the winding number decide inside and outside at random
    // (issue 11: the box inflated by 24 % without a word): the flow without them is right.
    std::string orientation;
    if (pcl_ext::detail::checkInputOrientation (getClassName (), in, search, last_warnings_, orientation) >
        pcl_ext::numerics::kOrientationDisagreementUnoriented)
    {
      warn (orientation + "; they are ignored (PCA normals, and the flow decides inside and outside)");
      in.normals.clear ();
    }
  }
  // No usable oriented normals: PCA normals oriented by a coarse field, for the winding-number
  // start (orient_missing_normals; the tagging and closing start fills handles and splits thin
  // parts that the winding number keeps: doc/TUNING.md).
  normals_estimated_ = false;
  double orientation_seconds = 0.0;
  if (in.normals.empty () && params_.orient_missing_normals)
  {
    const auto t_orient = std::chrono::steady_clock::now ();
    pcl::PointCloud<pcl::PointXYZ> xyz;
    xyz.resize (in.points.size ());
    for (std::size_t i = 0; i < in.points.size (); ++i)
    {
      const PointT& q = (*input_)[in.original[i]];
      xyz[i] = pcl::PointXYZ (q.x, q.y, q.z);
    }
    pcl_ext::NormalOrientationOptions opts;
    bool cancelled = false;
    if (progress_)
      opts.progress = [this, &cancelled] (double, const std::string& phase) {
        cancelled = cancelled || !progress_ (0.0, "orienting normals: " + phase);
        return !cancelled;
      };
    pcl::PointCloud<pcl::PointNormal> oriented;
    pcl_ext::NormalOrientationResult orientation;
    const pcl_ext::numerics::Status st = pcl_ext::estimateOrientedNormals (xyz, oriented, opts, &orientation);
    if (st.ok && oriented.size () == in.points.size ())
    {
      in.normals.resize (in.points.size ());
      for (std::size_t i = 0; i < oriented.size (); ++i)
        in.normals[i] = Eigen::Vector3d (oriented[i].normal_x, oriented[i].normal_y, oriented[i].normal_z).normalized ();
      normals_estimated_ = true;
    }
    else if (cancelled)
    {
      result_.cancelled = true;
      pcl_ext::detail::reportSolveFailure (getClassName (), true, st.message, last_error_);
      return false;
    }
    else
      warn ("orienting estimated normals failed (" + st.message + "); the tagging and closing start is used");
    orientation_seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - t_orient).count ();
  }
  // With oriented normals, each sheet's noise on its own (a sparse thin wall's two sides are not
  // noise; point_statistics.h).
  const pcl_ext::numerics::NoiseEstimate noise =
      pcl_ext::numerics::estimateNoise (in.points, search, 16, 2000, in.normals.empty () ? nullptr : &in.normals);
  noise_ = noise;
  smoothed_ = params_.smoothing > 0 || (params_.smoothing < 0 && noise.ratio () > params_.noise_ratio);
  // Oriented normals for the winding-number initialisation: the input's or the estimated ones
  // (empty when there are none).
  if (!smoothed_)
  {
    const bool ok = solve (in, search, t0, mesh, frame, in.normals);
    result_.outliers_removed = in.outliers;
    result_.normals_estimated = normals_estimated_;
    result_.orientation_seconds = orientation_seconds;
    return ok;
  }

  // Noise of the order of the spacing: the interpolating RBF would follow it (the surface settles
  // on the noise's outer layer), so the points are first projected by moving least squares.
  const double smoothing_radius = params_.smoothing_radius * std::max (noise.spacing, 3.0 * noise.sigma);
  pcl_ext::detail::PreparedInput sin;
  std::vector<Eigen::Vector3d> oriented_normals;
  if (!in.normals.empty ())
  {
    // Oriented normals: each sheet smoothed on its own (mls_smoothing.h: PCL's MLS averages two
    // sheets closer than its radius into one).
    sin.frame = in.frame;
    sin.original = in.original;
    sin.compact = in.compact;
    sin.outliers = in.outliers;
    pcl_ext::detail::smoothOrientedByMLS (in.points, in.normals, search, smoothing_radius, sin.points, sin.normals);
    oriented_normals = sin.normals;
  }
  else
  {
    // (on the coordinates alone: one MLS instantiation serves every point type; mls_smoothing.h)
    auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
    xyz->resize (input_->size ());
    xyz->width = input_->width;
    xyz->height = input_->height;
    for (std::size_t i = 0; i < input_->size (); ++i)
      (*xyz)[i] = pcl::PointXYZ ((*input_)[i].x, (*input_)[i].y, (*input_)[i].z);
    auto smooth = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
    pcl::Indices corresponding;
    pcl_ext::detail::smoothByMLS (xyz, pcl::Indices (in.original.begin (), in.original.end ()),
                                  smoothing_radius * in.frame.scale, *smooth, corresponding);
    xyz.reset ();
    pcl::Indices all (smooth->size ());
    for (std::size_t i = 0; i < all.size (); ++i)
      all[i] = static_cast<pcl::index_t> (i);
    pcl_ext::detail::prepareInput (*smooth, all, true, sin);
  }
  if (pcl_ext::numerics::Status s = pcl_ext::detail::checkGeometry (sin, 10); !s.ok)
  {
    fail ("after smoothing: " + s.message);
    return false;
  }
  const std::vector<std::string> warnings_before = last_warnings_;
  bool ok;
  {
    const pcl_ext::numerics::PointIndex smooth_search (sin.points);
    ok = solve (sin, smooth_search, t0, mesh, frame, oriented_normals);
  }
  // The automatic smoothing flattens parts as thin as the noise it measured (blades, drum walls),
  // and a noise estimate on sparse or thin-walled samples can be the spacing's, not noise: when
  // its surface leaves part of the data off it (kIncompleteCoverage), the unsmoothed input is run
  // too and kept when its surface does not (doc/TUNING.md "unsmoothed_on_lost_data"; one that
  // still loses data may have lost it elsewhere: a thin fin holed between samples).
  if (ok && params_.smoothing < 0 && params_.unsmoothed_on_lost_data && result_.sample_coverage < pcl_ext::kIncompleteCoverage &&
      !result_.cancelled)
  {
    const double smoothed_coverage = result_.sample_coverage;
    pcl_ext::numerics::LevelSetPDEResult smoothed_result = std::move (result_);
    pcl_ext::numerics::IndexedMesh smoothed_mesh = std::move (mesh);
    const pcl_ext::numerics::Frame smoothed_frame = frame;
    const double smoothed_cell = attribute_cell_;
    std::vector<std::string> smoothed_warnings = last_warnings_;
    last_warnings_ = warnings_before;
    smoothed_ = false;
    result_ = pcl_ext::numerics::LevelSetPDEResult ();
    mesh = pcl_ext::numerics::IndexedMesh ();
    const bool raw = solve (in, search, t0, mesh, frame, in.normals);
    if (result_.cancelled)
      return false;
    if (raw && result_.sample_coverage >= pcl_ext::kIncompleteCoverage)
    {
      result_.unsmoothed_retry = true;
      std::ostringstream o;
      o << "the input smoothed for noise (sigma / spacing " << std::setprecision (3) << noise.ratio ()
        << ") gave a surface within 3 voxels of only " << 100.0 * smoothed_coverage
        << " % of the points; the unsmoothed input's passes by " << 100.0 * result_.sample_coverage
        << " %, and is kept (setSmoothing (1) keeps the smoothing)";
      warn (o.str ());
    }
    else
    {
      result_ = std::move (smoothed_result);
      mesh = std::move (smoothed_mesh);
      frame = smoothed_frame;
      attribute_cell_ = smoothed_cell;
      last_warnings_ = std::move (smoothed_warnings);
      last_error_.clear ();
      smoothed_ = true;
    }
  }
  result_.outliers_removed = in.outliers;
  result_.normals_estimated = normals_estimated_;
  result_.orientation_seconds = orientation_seconds;
  return ok;
}

template <typename PointT> bool
pcl::LevelSetPDE<PointT>::solve (const pcl_ext::detail::PreparedInput& in,
                                 const pcl_ext::numerics::NeighborSearch& search,
                                 std::chrono::steady_clock::time_point t0,
                                 pcl_ext::numerics::IndexedMesh& mesh, pcl_ext::numerics::Frame& frame,
                                 const std::vector<Eigen::Vector3d>& oriented_normals)
{
  pcl_ext::numerics::RbfDistance rbf;
  pcl_ext::numerics::RbfDistanceParameters rbf_params = params_.rbf;
  if (smoothed_)
    rbf_params.regularization = std::max (rbf_params.regularization, params_.smoothed_regularization);
  // Overall progress: the patches 0 - 5 %, the flow the rest.
  constexpr double kRbfShare = 0.05;
  pcl_ext::numerics::ProgressCallback rbf_progress, flow_progress;
  if (progress_)
  {
    rbf_progress = [this] (double f, const std::string& phase) { return progress_ (kRbfShare * f, phase); };
    flow_progress = [this] (double f, const std::string& phase) { return progress_ (kRbfShare + (1.0 - kRbfShare) * f, phase); };
  }
  if (pcl_ext::numerics::Status s = rbf.build (in.points, in.normals, search, rbf_params, rbf_progress); !s.ok)
  {
    result_.cancelled = s.message == "cancelled";
    if (result_.cancelled)
      pcl_ext::detail::reportSolveFailure (getClassName (), true, s.message, last_error_);
    else
      fail (s.message);
    return false;
  }
  const double rbf_seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  pcl_ext::numerics::LevelSetPDEParameters params = params_;
  if (normals_estimated_)
    params.force_undecisive_winding = false;
  if (smoothed_ && !params_.compensate_smoothed_input)
    params.curvature_compensation = false;
  if (smoothed_)
  {
    params.band_width = params_.smoothed_band_width;
    // Bridges a start grows through noise lie near noisy samples: coverage does not tell them.
    params.simple_erosion_on_lost_data = false;
  }
  // The data projection fits the samples' normals too: with PCA normals (none given) it did worse
  // than the RBF's zero set on the corpus, and smoothed input's surface is the MLS points'.
  if (params.data_projection < 0)
    params.data_projection = (smoothed_ || in.normals.empty () || normals_estimated_) ? 0 : 1;
  if (pcl_ext::numerics::Status s = pcl_ext::numerics::solveLevelSetPDE (rbf, params, result_, flow_progress, oriented_normals);
      !s.ok)
  {
    pcl_ext::detail::reportSolveFailure (getClassName (), result_.cancelled, s.message, last_error_);
    return false;
  }
  result_.rbf_seconds = rbf_seconds;
  double coverage = 0.0;
  if (std::string collapsed = pcl_ext::detail::collapseProblem (in, result_.mesh, 1.0 / result_.resolution, &coverage);
      !collapsed.empty ())
  {
    // An automatic resolution tries what the message would advise: coarser cells (a surface that
    // sags between sparse samples or walls without samples holds at a coarser grid; issue 21), at
    // most two halvings. A given resolution is the user's: reported as it is.
    if (params_.resolution == 0)
    {
      using pcl_ext::detail::RetryOutcome;
      const pcl_ext::numerics::ResolutionChoice choice = result_.resolution_choice;
      const int first = result_.resolution;
      const bool going = pcl_ext::detail::retryAtCoarserCells (getClassName (), first, [] (int r) { return r >= 16; }, [&] (int r) {
        params.resolution = r;
        pcl_ext::numerics::LevelSetPDEResult alt;
        const pcl_ext::numerics::Status t = pcl_ext::numerics::solveLevelSetPDE (rbf, params, alt, flow_progress, oriented_normals);
        if (alt.cancelled)
        {
          result_.cancelled = true;
          return RetryOutcome::cancelled;
        }
        if (!t.ok || !pcl_ext::detail::collapseProblem (in, alt.mesh, 1.0 / alt.resolution, &coverage).empty ())
          return RetryOutcome::failed;
        alt.resolution_choice = choice;
        alt.rbf_seconds = rbf_seconds;
        result_ = std::move (alt);
        return RetryOutcome::adopted;
      }, collapsed, last_warnings_, last_error_);
      if (!going)
        return false;
    }
    if (!collapsed.empty ())
    {
      fail (collapsed);
      return false;
    }
  }
  if (result_.winding_forced)
  {
    std::ostringstream o;
    o << "the start from the tagging lost the surface, so the normals' winding number decided the inside although "
         "only " << std::setprecision (3) << 100.0 * result_.refused_winding_decisive
      << " % of the volume away from the data is decisive (winding_decisive " << params_.winding_decisive
      << "): an open scan, whose opening is now filled (trim it), or inconsistently oriented normals";
    warn (o.str ());
  }
  if (result_.raised_resolution > 0)
    warn ("resolution raised from " + std::to_string (std::max (16, result_.resolution_choice.resolution)) + " to " +
          std::to_string (result_.raised_resolution) +
          ": at the chosen cells the normals' winding number enclosed no volume beyond the 3 voxels next to the "
          "samples (parts thinner than about 6 cells), and the start without it loses such parts");
  if (!result_.refine_skipped.empty ())
    warn ("no local refinement: " + result_.refine_skipped);
  if (result_.clamped_resolution > 0)
  {
    warn ("resolution clamped to " + std::to_string (result_.clamped_resolution) +
          ": the surface vanished at resolution " + std::to_string (result_.vanished_resolution) + " (" +
          pcl_ext::numerics::vanishedCause (rbf.meanSpacing (), result_.vanished_resolution) + ")");
  }
  if (result_.components > result_.initial_components && result_.initial_components > 0)
  {
    // At the samples' density cap finer cells do not hold a thinner part (the flow pulls the
    // surface through between the samples, doc/ARCHITECTURE.md "Resolution"): the advice is then
    // the data's, not a resolution.
    const bool capped = params_.resolution == 0 && result_.resolution_choice.limited_by == "density cap";
    warn ("the flow split the surface into " + std::to_string (result_.components) + " components (the initial "
          "surface had " + std::to_string (result_.initial_components) + "): parts thinner than about two voxels "
          "pinched off; " +
          (capped ? "the resolution (" + std::to_string (result_.resolution) +
                      ") is already the finest the samples' spacing supports, so denser samples would hold them"
                  : "raise the resolution (now " + std::to_string (result_.resolution) + ")"));
  }
  result_.sample_coverage = coverage;
  if (const std::string incomplete = pcl_ext::detail::incompleteWarning (coverage); !incomplete.empty ())
    warn (incomplete);
  result_.field.setFrame (in.frame);
  mesh = result_.mesh;
  frame = in.frame;
  attribute_cell_ = in.frame.scale / result_.resolution;
  return true;
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::performReconstruction (pcl::PolygonMesh& output)
{
  attribute_indices_.clear ();
  pcl_ext::detail::emitPolygonMesh ([this] (auto& mesh, auto& frame) { return run (mesh, frame); }, output);
  pcl_ext::detail::finishMesh (getClassName (), *input_, attribute_indices_, attribute_cell_, vertex_attributes_, trim_,
                               output, last_warnings_, last_error_);
  attribute_indices_.clear ();
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::performReconstruction (pcl::PointCloud<PointT>& points, std::vector<pcl::Vertices>& polygons)
{
  pcl_ext::detail::emitPointsAndPolygons ([this] (auto& mesh, auto& frame) { return run (mesh, frame); }, points,
                                          polygons);
}
