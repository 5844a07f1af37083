// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/resolution_choice.h>

#include <pcl_ext/core/parallel.h>
#include <pcl_ext/geometry/point_statistics.h>


#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace pcl_ext {
namespace numerics {

namespace {

/// Samples examined for thin features (evenly strided over the input).
constexpr long kFeatureSamples = 20000;
/// A feature counts when at least this many sampled points see it, and this share of them.
constexpr std::size_t kFeatureMinSamples = 10;
constexpr double kFeatureMinFraction = 0.002;
/// Along the normal, closer than this many sigma is the sample's own (noisy) sheet.
constexpr double kNoiseSigmas = 4.0;
/// |cos| of the normals above which two samples lie on facing sheets (45 degrees).
constexpr double kParallelSheets = 0.7;
/// Neighbours of the PCA normal when the input has none.
constexpr int kPcaNeighbours = 10;

int
roundUp (double r, int multiple)
{
  if (!(r < 1e9))
    return std::numeric_limits<int>::max () / 2;
  const int m = std::max (1, multiple);
  return static_cast<int> (std::ceil (std::max (r, 1.0) / m)) * m;
}

} // namespace

Status
validate (const ResolutionRule& r)
{
  if (!(r.cells_per_spacing > 0.0) || !(r.max_cells_per_spacing >= r.cells_per_spacing) || !(r.feature_cells > 0.0))
    return Status::failure ("resolution rule: cells per spacing and feature cells must be > 0, the cap at least the "
                            "cells per spacing");
  if (r.min_resolution < 8 || r.max_resolution < 8 || r.max_resolution > 1024)
    return Status::failure ("resolution rule: need min and max resolution in [8, 1024] (min " +
                            std::to_string (r.min_resolution) + ", max " + std::to_string (r.max_resolution) + ")");
  if (r.multiple < 1 || r.multiple > 64)
    return Status::failure ("resolution rule: the multiple must be in [1, 64]");
  if (!(r.count_reference >= 0.0) || !std::isfinite (r.count_reference))
    return Status::failure ("resolution rule: the count reference must be >= 0 (0: none)");
  if (r.sparse_min_resolution != 0 && (r.sparse_min_resolution < 8 || r.sparse_min_resolution > 1024))
    return Status::failure ("resolution rule: the sparse minimum must be 0 (none) or in [8, 1024]");
  return Status::success ();
}

std::string
ResolutionChoice::describe () const
{
  std::ostringstream o;
  o << resolution << " (automatic, limited by " << limited_by << "): samples "
    << std::setprecision (2) << std::fixed << spacing * resolution << " cells apart";
  if (feature > 0.0)
    o << ", thinnest part or gap " << feature * resolution << " cells (" << feature_samples << " samples)";
  else
    o << ", no part or gap thinner than the density's cells";
  if (sigma > 0.0)
    o << ", noise " << sigma * resolution << " cells";
  return o.str ();
}

ResolutionChoice
chooseResolution (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                  const NeighborSearch& search, const ResolutionRule& rule)
{
  ResolutionChoice c;
  const long n = static_cast<long> (points.size ());
  // A maximum below the minimum (a user's low bound) wins.
  const int min_resolution = std::min (rule.min_resolution, rule.max_resolution);
  c.spacing = nearestSpacing (points, search);
  if (n < 2 || !(c.spacing > 0.0))
  {
    c.resolution = std::clamp (roundUp (min_resolution, rule.multiple), min_resolution, rule.max_resolution);
    c.limited_by = "min_resolution";
    return c;
  }
  c.sigma = estimateNoise (points, search).sigma;
  const double density = rule.cells_per_spacing / c.spacing;
  double cap = std::min<double> (rule.max_cells_per_spacing / c.spacing, rule.max_resolution);
  double count_cap = std::numeric_limits<double>::infinity ();
  if (rule.count_reference > 0.0)
  {
    // From the rule's own minimum: a user's lower maximum bounds the result, not this law.
    count_cap = rule.min_resolution * std::sqrt (static_cast<double> (n) / rule.count_reference);
    // To the nearest multiple: a bound a hair below one (a 50 000-point input that lost 2 points as
    // outliers: 63.99) must not cost a whole step of cells (56 instead of 64).
    const int m = std::max (1, rule.multiple);
    count_cap = std::max (1.0, std::round (count_cap / m)) * m;
    c.count_resolution = static_cast<int> (std::floor (count_cap));
    cap = std::min (cap, count_cap);
  }
  c.density_resolution = roundUp (density, 1);
  c.cap_resolution = static_cast<int> (std::floor (cap));

  // Thin parts and gaps: only those thinner than feature_cells density cells ask for more.
  const double max_feature = rule.feature_cells / density;
  const double min_offset = std::max (c.spacing, kNoiseSigmas * c.sigma);
  if (max_feature > min_offset)
  {
    // Unit normal lines of every sample: the given ones, else PCA of the nearest kPcaNeighbours.
    std::vector<Eigen::Vector3d> lines (points.size (), Eigen::Vector3d::Zero ());
    const bool given = normals.size () == points.size ();
    detail::parallelFor (n, [&] (long i) {
      Eigen::Vector3d normal;
      if (given)
        normal = normals[i];
      else
      {
        thread_local std::vector<int> idx;
        thread_local std::vector<double> sqd;
        search.knn (points[i], kPcaNeighbours, idx, sqd);
        if (idx.size () < 4)
          return;
        normal = pcaNormal (points, idx);
      }
      const double len = normal.norm ();
      if (len > 1e-12 && std::isfinite (len))
        lines[i] = normal / len;
    }, 256);
    const long stride = std::max<long> (1, n / kFeatureSamples);
    const long m = (n + stride - 1) / stride;
    std::vector<double> seen (m, 0.0);
    const double radius = std::sqrt (2.0) * max_feature;
    detail::parallelFor (m, [&] (long s) {
      thread_local std::vector<int> idx;
      thread_local std::vector<double> sqd;
      const Eigen::Vector3d& p = points[s * stride];
      const Eigen::Vector3d& normal = lines[s * stride];
      if (normal.squaredNorm () == 0.0)
        return;
      search.radius (p, radius, idx, sqd);
      thread_local std::vector<double> hits;
      hits.clear ();
      for (std::size_t a = 0; a < idx.size (); ++a)
      {
        const Eigen::Vector3d d = points[idx[a]] - p;
        const double along = std::abs (d.dot (normal));
        if (along < min_offset || along > max_feature)
          continue;
        const double across2 = std::max (0.0, sqd[a] - along * along);
        // Within 45 degrees of the normal line, on a sheet facing this one (a concave crease's
        // other wall is seen too, but across it: not a gap).
        if (across2 <= along * along && std::abs (lines[idx[a]].dot (normal)) >= kParallelSheets)
          hits.push_back (along);
      }
      // The median of the samples across, not the nearest: a normal tilted by a neighbourhood that
      // spans both sides (PCA on a part two spacings thick) brings a few of them closer.
      if (!hits.empty ())
      {
        std::nth_element (hits.begin (), hits.begin () + hits.size () / 2, hits.end ());
        seen[s] = hits[hits.size () / 2];
      }
    }, 64);
    std::vector<double> found;
    found.reserve (m);
    for (double f : seen)
      if (f > 0.0)
        found.push_back (f);
    const std::size_t need = std::max (kFeatureMinSamples, static_cast<std::size_t> (std::ceil (kFeatureMinFraction * m)));
    c.feature_samples = found.size ();
    if (found.size () >= need)
    {
      // The thinnest feature that `need` samples agree on (the smallest values are the noisiest).
      std::nth_element (found.begin (), found.begin () + (need - 1), found.end ());
      c.feature = found[need - 1];
      c.feature_resolution = roundUp (rule.feature_cells / c.feature, 1);
    }
  }

  double r = std::max<double> (c.density_resolution, c.feature_resolution);
  c.limited_by = c.feature_resolution > c.density_resolution ? "feature" : "spacing";
  if (r > cap)
  {
    r = cap;
    c.limited_by = cap == count_cap ? "sample count"
                   : rule.max_cells_per_spacing / c.spacing <= rule.max_resolution ? "density cap"
                                                                                    : "max_resolution";
  }
  // A sparse input (the count bound below the minimum, sparse_min_resolution > 0): the minimum is
  // that bound rounded down to the multiple (not above the bound, as for the cap), not less than
  // sparse_min_resolution.
  int lowest = min_resolution;
  if (rule.sparse_min_resolution > 0 && count_cap < min_resolution)
  {
    const int m = std::max (1, rule.multiple);
    const int bound = static_cast<int> (std::floor (count_cap / m)) * m;
    lowest = std::min (min_resolution, std::max (rule.sparse_min_resolution, bound));
  }
  int res = roundUp (r, rule.multiple);
  if (res > cap && res - rule.multiple >= lowest)
    res -= rule.multiple; // the rounding must not cross the cap
  if (res < min_resolution && lowest < min_resolution)
  {
    res = std::max (res, lowest);
    if (res == lowest)
      c.limited_by = "sparse minimum"; // else the density, a feature or the count bound decided
  }
  else if (res < min_resolution)
  {
    res = min_resolution;
    // A maximum below the minimum is the bound that decided.
    c.limited_by = rule.max_resolution < rule.min_resolution ? "max_resolution" : "min_resolution";
  }
  c.resolution = std::min (res, rule.max_resolution);
  return c;
}

} // namespace numerics
} // namespace pcl_ext
