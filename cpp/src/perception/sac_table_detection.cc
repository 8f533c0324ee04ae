/* The support plane of an unorganized cloud: RANSAC with the up prior (DetectTableUnorganized). */
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>
#include <pcl/sample_consensus/ransac.h>

#include "height_scan.h"
#include "sac_plane_model.h"
#include "sati/perception/convex_outline.h"
#include "sati/perception/organized_cloud.h"
#include "sati/perception/plane_choice.h"
#include "sati/perception/table_detection.h"
#include "sati/perception/up_prior.h"

namespace sati::perception {
namespace {

using Clock = std::chrono::steady_clock;
/* qhull on every inlier costs tens of ms for a VGA floor; a stride keeps about 5000 of them
   (the outline moves inwards by at most the point spacing times the stride). */
constexpr std::size_t kMaxOutlinePoints = 5000;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

/* splitmix64 (Steele, Lea and Flood 2014), the sample's generator: a fixed seed gives the same
   sequence on every platform (std::uniform_int_distribution's mapping is the library's own)
   at a few cycles a draw. */
class SampleGenerator {
 public:
  /* Uniform in [0, bound) for bound > 0 (Lemire's multiply-shift: bias below bound / 2^64). */
  std::size_t Below(std::size_t bound) {
    std::uint64_t z = state_ += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return static_cast<std::size_t>((static_cast<unsigned __int128>(z) * bound) >> 64);
  }

 private:
  std::uint64_t state_ = 12345u;
};

/* One position drawn in each of `count` consecutive blocks of [0, n) (0 < count <= n, blocks
   of n / count rounded either way), increasing: each position is drawn with probability
   1 / its block's length. */
std::vector<std::size_t> BlockDraws(std::size_t n, std::size_t count) {
  SampleGenerator rng;
  std::vector<std::size_t> out(count);
  /* Block k ends at floor((k + 1) n / count) = (k + 1) q + floor((k + 1) r / count), the
     fraction carried from block to block (no division per block). */
  const std::size_t q = n / count, r = n % count;
  for (std::size_t k = 0, begin = 0, carried = 0; k < count; ++k) {
    std::size_t end = begin + q;
    carried += r;
    if (carried >= count) carried -= count, ++end;
    out[k] = begin + rng.Below(end - begin);
    begin = end;
  }
  return out;
}

/* One point at the drawn position of each of `count` blocks of cloud (0 < count < its size)
   into out; false, with out unspecified, at the first that is not finite. Written through a
   local pointer (push_back keeps the vector's end in memory), the points fetched some draws
   ahead (the frame was just received). */
bool DrawFromBlocks(const PointView& cloud, std::size_t count, pcl::PointCloud<pcl::PointXYZ>& out) {
  const std::vector<std::size_t> draws = BlockDraws(cloud.size(), count);
  out.resize(count);
  pcl::PointXYZ* const slots = out.points.data();
  constexpr std::size_t kAhead = 32;
  for (std::size_t k = 0; k < std::min(kAhead, count); ++k) __builtin_prefetch(cloud.bytes(draws[k]));
  for (std::size_t k = 0; k < count; ++k) {
    if (k + kAhead < count) __builtin_prefetch(cloud.bytes(draws[k + kAhead]));
    const Eigen::Vector3f p = cloud[draws[k]];
    if (!p.allFinite()) return false;
    slots[k] = pcl::PointXYZ(p.x(), p.y(), p.z());
  }
  return true;
}

/* The same draw over the `finite` finite points of cloud in their order, `count` of them
   (0 < count <= finite; all when equal), into out, picked up in one pass. */
void DrawFromFinite(const PointView& cloud, std::size_t finite, std::size_t count,
                    pcl::PointCloud<pcl::PointXYZ>& out) {
  const std::vector<std::size_t> picks = BlockDraws(finite, count);
  out.resize(count);
  pcl::PointXYZ* const slots = out.points.data();
  std::size_t ordinal = 0, next = 0;  // finite points before the block; picks taken
  internal::ScanFinite(cloud, [&](std::size_t first, unsigned mask) {
    const auto hits = static_cast<std::size_t>(__builtin_popcount(mask));
    for (; next < count && picks[next] < ordinal + hits; ++next) {
      unsigned bits = mask;
      for (std::size_t skip = picks[next] - ordinal; skip > 0; --skip) bits &= bits - 1;
      const Eigen::Vector3f p = cloud[first + static_cast<std::size_t>(__builtin_ctz(bits))];
      slots[next] = pcl::PointXYZ(p.x(), p.y(), p.z());
    }
    ordinal += hits;
  });
}

/* Up to `count` finite points of cloud, by a jittered systematic draw with a fixed-seed
   generator (the same cloud always gives the same plane): the points are split into `count`
   consecutive blocks and one point at a random position of each is kept. Every point is as
   likely to be drawn (within the blocks' rounding) whatever the order of the points, and the
   reads run forward through the frame, one point in each block, without a pass over it.
   `finite` is the number of finite points. When every drawn point is finite it is taken to be
   all of them: exact for a cloud without missing returns, and otherwise short by returns that
   every block's draw missed (with m blocks of n points, k missing returns all escape with
   probability about exp(-k m / n): 1 % for k = 4.6 n / m, 0.1 % of a VGA frame's points at
   the default 5000 blocks). Else they are counted and the blocks split the finite points in
   their order, which draws the same sample as from the cloud with its missing returns
   removed. */
pcl::PointCloud<pcl::PointXYZ>::Ptr FiniteSample(const PointView& cloud, int count, std::size_t& finite) {
  const std::size_t wanted = static_cast<std::size_t>(std::max(0, count));
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  if (0 < wanted && wanted < cloud.size() && DrawFromBlocks(cloud, wanted, *out)) {
    finite = cloud.size();
    return out;
  }
  finite = CountFinitePoints(cloud);
  const std::size_t drawn = std::min(finite, wanted);
  out->clear();
  if (drawn > 0) DrawFromFinite(cloud, finite, drawn, *out);
  return out;
}

/* The least-squares plane (PCA) of the full cloud's points within a distance of a RANSAC
   plane, their count, and every stride-th of them for the outline, whose mean the plane
   passes through. */
struct Refitted {
  Eigen::Vector4d plane;
  int count = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  pcl::PointCloud<pcl::PointXYZ> outline;
};

/* Keeps the orientation of plane. One pass over the cloud instead of a copy of the inliers (a
   VGA floor's are megabytes, allocated and faulted in per frame): the stride comes from the
   expected inlier count (the sample's, scaled), so about max_outline inliers are kept, and the
   plane is fitted to those (thousands of points spread over the plane fit it to well under the
   noise; the count is of every inlier). */
Refitted Refit(const PointView& cloud, const Eigen::Vector4d& plane, double threshold,
               std::size_t max_outline, std::size_t expected) {
  const std::size_t stride = std::max<std::size_t>(1, expected / std::max<std::size_t>(1, max_outline));
  Refitted out;
  out.plane = plane;
  const Eigen::Vector3f n = plane.head<3>().cast<float>();
  const float d = static_cast<float>(plane[3]), t = static_cast<float>(threshold);
  std::size_t k = 0, next_kept = 0;  // every stride-th inlier is kept (no division per inlier)
  /* Room for every kept inlier, written through a local pointer and count: push_back kept the
     vector's end in memory, a store-forwarding chain through every kept point. */
  out.outline.resize(cloud.size() / stride + 1);
  pcl::PointXYZ* const slots = out.outline.points.data();
  std::size_t kept_count = 0;
  auto keep = [&](std::size_t i) {
    const Eigen::Vector3f p = cloud[i];
    slots[kept_count++] = pcl::PointXYZ(p.x(), p.y(), p.z()), next_kept += stride;
  };
  /* The band [-t, t] is |h| <= t (NaN fails both). */
  internal::ScanHeightBand(cloud, n, d, -t, t, [&](std::size_t first, unsigned mask) {
    const auto hits = static_cast<std::size_t>(__builtin_popcount(mask));
    if (k + hits <= next_kept) {
      k += hits;
      return;
    }
    for (; mask != 0; mask &= mask - 1, ++k)  // a kept inlier in this block
      if (k == next_kept) keep(first + static_cast<std::size_t>(__builtin_ctz(mask)));
  });
  out.count = static_cast<int>(k);
  out.outline.resize(kept_count);
  if (out.outline.size() < 3) return out;
  /* The moments about the first kept inlier, in double: no cancellation for clouds far from
     the origin, and only the 6 distinct second moments. Plain scalars: an Eigen vector sum
     here went through the stack, one store-forwarding stall per point. */
  const pcl::PointXYZ& origin = out.outline.points.front();
  double sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (const auto& p : out.outline.points) {
    const double qx = p.x - origin.x, qy = p.y - origin.y, qz = p.z - origin.z;  // float differences
    sx += qx, sy += qy, sz += qz;
    xx += qx * qx, xy += qx * qy, xz += qx * qz;
    yy += qy * qy, yz += qy * qz, zz += qz * qz;
  }
  const double kept = static_cast<double>(out.outline.size());
  Eigen::Matrix3d outer;
  outer << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  const Eigen::Vector3d local_mean = Eigen::Vector3d(sx, sy, sz) / kept;
  const Eigen::Matrix3d cov = outer / kept - local_mean * local_mean.transpose();
  out.mean = local_mean + origin.getVector3fMap().cast<double>();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  if (normal.dot(plane.head<3>()) < 0) normal = -normal;
  out.plane << normal, -normal.dot(out.mean);
  return out;
}

/* The planes RANSAC finds in the sample, and the sample's inliers of each. */
struct SampledPlanes {
  std::vector<PlaneCandidate> candidates;
  std::vector<pcl::PointCloud<pcl::PointXYZ>> inliers;
};

/* One RANSAC plane of cloud within the cone around up, unit and on the sensor's side, and the
   indices of its inliers; false when none is found. What pcl::SACSegmentation does for
   SACMODEL_PERPENDICULAR_PLANE and SAC_RANSAC without coefficient optimisation (Refit fits
   every inlier of the full cloud), on a model that counts inliers 8 at a time: the same
   hypotheses, the same plane. */
bool SacPlane(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, const UpPrior& prior, const SegmentParams& params,
              Eigen::Vector4d& plane, pcl::PointIndices& inliers) {
  auto model = std::make_shared<internal::CountingPlaneModel>(cloud);
  model->setAxis(prior.up.cast<float>());  // normal along the axis, within eps
  model->setEpsAngle(prior.max_angle);
  pcl::RandomSampleConsensus<pcl::PointXYZ> sac(model, params.sac_distance_threshold);
  sac.setMaxIterations(params.sac_max_iterations);
  Eigen::VectorXf coefficients;
  if (!sac.computeModel()) return false;
  sac.getInliers(inliers.indices);
  sac.getModelCoefficients(coefficients);
  if (coefficients.size() != 4 || inliers.indices.size() < 3) return false;
  plane = Eigen::Vector4d(coefficients[0], coefficients[1], coefficients[2], coefficients[3]);
  plane /= plane.head<3>().norm();
  if (plane[3] < 0) plane = -plane;  // the sensor's side
  return true;
}

/* RANSAC finds planes whose normal lies in the cone either way. One seen from behind (a wall
   ahead of a camera pitched down) is dropped with its inliers; an up-facing one is kept with
   its support, centroid and `above` (scaled from the sample to the cloud by scale), and it is
   dropped with every point within kSupportMinRise of it (the foot of what stands on it, a
   second, noisier copy of the same floor: nothing there is another level). The search
   repeats, up to kRounds planes, while what is left could still be a support
   (table_min_support of the sample). */
SampledPlanes FindPlanes(const pcl::PointCloud<pcl::PointXYZ>::Ptr& all, const UpPrior& prior,
                         const SegmentParams& params, double scale) {
  constexpr int kRounds = 4;
  SampledPlanes out;
  const double min_cos = std::cos(prior.max_angle);
  const auto needed = std::max<std::size_t>(3, static_cast<std::size_t>(std::ceil(params.table_min_support * all->size())));
  pcl::PointCloud<pcl::PointXYZ>::Ptr rest = all;
  for (int round = 0; round < kRounds && rest->size() >= needed; ++round) {
    PlaneCandidate candidate;
    pcl::PointIndices sample_inliers;
    if (!SacPlane(rest, prior, params, candidate.coefficients, sample_inliers)) break;
    candidate.support = static_cast<int>(sample_inliers.indices.size() * scale);
    std::vector<unsigned char> drop(rest->size(), 0);  // bytes: no bit arithmetic per point
    pcl::PointCloud<pcl::PointXYZ> inliers;
    inliers.reserve(sample_inliers.indices.size());
    for (int k : sample_inliers.indices) {
      drop[static_cast<std::size_t>(k)] = 1;
      inliers.push_back(rest->points[static_cast<std::size_t>(k)]);
    }
    /* A plane of the cone can cut a wall in a strip of inliers; their least-squares plane
       is then the wall's, outside the cone. */
    const bool facing = candidate.coefficients.head<3>().dot(prior.up) >= min_cos;
    Refitted fit;
    if (facing) fit = Refit(inliers, candidate.coefficients, params.sac_distance_threshold, inliers.size(), inliers.size());
    if (fit.count >= 3 && fit.plane.head<3>().dot(prior.up) >= min_cos) {
      candidate.coefficients = fit.plane;
      candidate.centroid = fit.mean;
      candidate.above = static_cast<int>(CountPointsAbove(*all, fit.plane, params) * scale);
      /* Another support within kSupportMinRise of this one would be on its level
         (ChooseSupportPlane): the next rounds look only farther away, on fewer points. */
      const Eigen::Vector3f n = fit.plane.head<3>().cast<float>();
      const auto d = static_cast<float>(fit.plane[3]);
      const auto foot = static_cast<float>(std::max(params.sac_distance_threshold, kSupportMinRise));
      for (std::size_t k = 0; k < rest->size(); ++k)
        drop[k] |= std::abs(n.dot(rest->points[k].getVector3fMap()) + d) <= foot;
      inliers = std::move(fit.outline);
    } else {
      if (fit.count >= 3) candidate.coefficients = fit.plane;
      inliers.clear();
    }
    out.candidates.push_back(candidate);
    out.inliers.push_back(std::move(inliers));
    pcl::PointCloud<pcl::PointXYZ>::Ptr next(new pcl::PointCloud<pcl::PointXYZ>);
    next->reserve(rest->size());
    for (std::size_t k = 0; k < rest->size(); ++k)
      if (!drop[k]) next->push_back(rest->points[k]);
    rest = next;
  }
  return out;
}

}  // namespace

TableDetection DetectTableUnorganized(const PointView& cloud, const UpPrior& prior, const SegmentParams& params) {
  if (cloud.size() < 3) throw std::invalid_argument("DetectTableUnorganized needs at least 3 points");
  TableDetection out;
  out.prior = prior;
  auto t0 = Clock::now();
  std::size_t finite = 0;
  auto sample = FiniteSample(cloud, params.sac_sample_points, finite);
  out.normals_ms = MsSince(t0);  // the unorganized path has no normals: this is the sampling

  t0 = Clock::now();
  const SampledPlanes planes = FindPlanes(sample, prior, params, static_cast<double>(finite) / sample->size());
  std::vector<PlaneCandidate> candidates = planes.candidates;
  out.planes_found = static_cast<int>(candidates.size());
  out.planes_ms = MsSince(t0);

  t0 = Clock::now();
  /* What a raised plane carries decides whether it is the work surface, counted on the sample. */
  const double scale = static_cast<double>(finite) / sample->size();
  for (int i : RaisedCandidates(candidates, prior, static_cast<int>(finite), 3, params)) {
    PlaneCandidate& c = candidates[static_cast<std::size_t>(i)];
    const auto hull = PlaneConvexHull(planes.inliers[static_cast<std::size_t>(i)], c.coefficients);
    c.carried = static_cast<int>(CountPointsOver(*sample, c.coefficients, hull, params) * scale);
  }
  const PlaneChoice choice = ChooseSupportPlane(candidates, prior, static_cast<int>(finite), 3, 1.0, params);
  if (choice.index < 0) {
    out.message = choice.message;
    out.hull_ms = MsSince(t0);
    return out;
  }
  const Refitted support = Refit(cloud, choice.coefficients, params.sac_distance_threshold, kMaxOutlinePoints,
                                 static_cast<std::size_t>(candidates[static_cast<std::size_t>(choice.index)].support));
  if (support.count < 3 || AngleToUp(support.plane.head<3>(), prior) > prior.max_angle) {
    out.message = support.count < 3 ? "the support plane has a degenerate outline"
                                    : "the support plane tilts out of the cone around up once fitted to every point";
    out.hull_ms = MsSince(t0);
    return out;
  }
  Table table;
  table.coefficients = support.plane;
  table.normal = table.coefficients.head<3>();
  table.angle_to_up = AngleToUp(table.normal, prior);
  table.confidence = choice.confidence;
  table.inlier_count = support.count;
  table.centroid = support.mean;
  table.hull = PlaneConvexHull(support.outline, table.coefficients);
  out.hull_ms = MsSince(t0);
  if (table.hull.size() < 3) {
    out.message = "the support plane has a degenerate outline";
    return out;
  }
  out.table = std::move(table);
  return out;
}

}  // namespace sati::perception
