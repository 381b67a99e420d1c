/**
 * @file table.cpp
 * @brief Steps 1 to 5 of ObjectSizeEstimator (steps.h): crop, voxels, the RANSAC table, its outline, the object
 * clusters.
 */
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>

#include <pcl/pcl_config.h>

#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/extract_polygonal_prism_data.h>
#include <pcl/surface/convex_hull.h>

#include "object_size/steps.h"

namespace object_size
{
namespace steps
{
namespace
{
constexpr int64_t kKeyOffset = int64_t(1) << 20;
constexpr uint64_t kKeyMask = (uint64_t(1) << 21) - 1;
constexpr uint64_t kEmptyKey = ~uint64_t(0);

/// Removes @p inliers (indices of a cloud of @p size points) from @p remaining.
void removeInliers(std::vector<int>& remaining, const std::vector<int>& inliers, size_t size)
{
  std::vector<char> is_inlier(size, 0);
  for (int i : inliers)
    is_inlier[i] = 1;
  remaining.erase(std::remove_if(remaining.begin(), remaining.end(), [&](int i) { return is_inlier[i]; }),
                  remaining.end());
}

/// One RANSAC plane among @p remaining voxels, refined and normalised; false when there is none.
bool fitPlane(const Cloud::Ptr& centroids, const std::vector<int>& remaining, const Params& params,
              Eigen::VectorXf& coeffs, std::vector<int>& inliers)
{
  auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(centroids, remaining);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, params.plane_distance);
  ransac.setMaxIterations(params.plane_max_iterations);
  if (!ransac.computeModel())
    return false;
  Eigen::VectorXf refined;
  ransac.getInliers(inliers);
  ransac.getModelCoefficients(coeffs);
  if (inliers.size() < 3 || coeffs.size() != 4)
    return false;
  model->optimizeModelCoefficients(inliers, coeffs, refined);
  if (refined.size() == 4 && refined.allFinite() && refined.head<3>().norm() > 1e-6f)
    coeffs = refined;
  coeffs /= coeffs.head<3>().norm();
  model->selectWithinDistance(coeffs, params.plane_distance, inliers);
  return true;
}

/// Turns the plane @p c to face up (towards the sensor with auto_up, else along Params::up); its tilt from up
/// (0 with auto_up).
float orientUp(Eigen::Vector4f& c, const Cloud& cloud, const Params& params)
{
  if (params.auto_up)
  {
    const Eigen::Vector3f origin = cloud.sensor_origin_.head<3>();
    if (c.head<3>().dot(origin) + c[3] < 0.f)
      c = -c;
    return 0.f;
  }
  if (c.head<3>().dot(params.up) < 0.f)
    c = -c;
  return std::acos(std::clamp(c.head<3>().dot(params.up), -1.f, 1.f));
}

/// Why findTable() found no table: only walls (PLANE_NOT_HORIZONTAL), or no plane large enough (NO_PLANE).
void noTable(int walls, float wall_tilt, size_t min_inliers, size_t num_voxels, size_t best_rejected_size,
             const Params& params, Result& r)
{
  if (walls > 0)
  {
    r.status = Status::kPlaneNotHorizontal;
    r.message = format(
        "PLANE_NOT_HORIZONTAL: %d plane(s) found, the least tilted %.1f deg from up (max_tilt %.1f deg); a wall? "
        "check up/max_tilt",
        walls, wall_tilt * 180.0 / M_PI, params.max_tilt * 180.0 / M_PI);
    return;
  }
  r.status = Status::kNoPlane;
  r.message = format(
      "NO_PLANE: no plane with %zu inliers (min_plane_points %d, min_plane_fraction %.2f of %zu points); best %zu",
      min_inliers, params.min_plane_points, params.min_plane_fraction, num_voxels, best_rejected_size);
}
}  // namespace

bool cropToWorkspace(const Cloud& cloud, const Params& params, std::vector<int>& valid, Result& r)
{
  valid.reserve(cloud.size());
  size_t finite = 0;
  for (size_t i = 0; i < cloud.size(); ++i)
  {
    const auto& p = cloud[i];
    if (!(std::abs(p.x) < kMaxCoordinate && std::abs(p.y) < kMaxCoordinate && std::abs(p.z) < kMaxCoordinate))
      continue;  // also NaN and inf
    ++finite;
    if (p.x < params.workspace_min.x() || p.y < params.workspace_min.y() || p.z < params.workspace_min.z() ||
        p.x > params.workspace_max.x() || p.y > params.workspace_max.y() || p.z > params.workspace_max.z())
      continue;
    valid.push_back(static_cast<int>(i));
  }
  if (!valid.empty())
    return true;
  r.status = Status::kNoValidPoints;
  r.message = finite == 0
                  ? format("NO_VALID_POINTS: all %zu points are NaN or infinite", cloud.size())
                  : format("NO_VALID_POINTS: none of the %zu finite points lies inside the workspace box", finite);
  return false;
}

void voxelise(const Cloud& cloud, const std::vector<int>& indices, float leaf, Voxels& out)
{
  out.centroids.clear();
  out.voxel_of.assign(indices.size(), -1);
  if (leaf <= 0.f)
  {
    out.centroids.reserve(indices.size());
    for (size_t i = 0; i < indices.size(); ++i)
    {
      out.centroids.push_back(cloud[indices[i]]);
      out.voxel_of[i] = static_cast<int>(i);
    }
    return;
  }
  // Open addressing hash on the packed voxel key: one pass, no sort, order of first appearance (deterministic).
  size_t capacity = 16;
  while (capacity < 2 * indices.size())
    capacity <<= 1;
  const int shift = 64 - __builtin_ctzll(capacity);
  std::vector<uint64_t> keys(capacity, kEmptyKey);
  std::vector<int> slots(capacity, -1);
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  const float inv = 1.f / leaf;
  uint64_t last_key = kEmptyKey;
  int last_voxel = -1;
  for (size_t i = 0; i < indices.size(); ++i)
  {
    const auto& p = cloud[indices[i]];
    const uint64_t kx = uint64_t(int64_t(std::floor(p.x * inv)) + kKeyOffset) & kKeyMask;
    const uint64_t ky = uint64_t(int64_t(std::floor(p.y * inv)) + kKeyOffset) & kKeyMask;
    const uint64_t kz = uint64_t(int64_t(std::floor(p.z * inv)) + kKeyOffset) & kKeyMask;
    const uint64_t key = (kx << 42) | (ky << 21) | kz;
    int voxel = last_voxel;
    if (key != last_key)
    {
      size_t slot = (key * 0x9E3779B97F4A7C15ull) >> shift;
      while (keys[slot] != kEmptyKey && keys[slot] != key)
        slot = (slot + 1) & (capacity - 1);
      if (keys[slot] == kEmptyKey)
      {
        keys[slot] = key;
        slots[slot] = static_cast<int>(sums.size());
        sums.emplace_back(Eigen::Vector3d::Zero());
        counts.push_back(0);
      }
      voxel = slots[slot];
      last_key = key;
      last_voxel = voxel;
    }
    sums[voxel] += Eigen::Vector3d(p.x, p.y, p.z);
    ++counts[voxel];
    out.voxel_of[i] = voxel;
  }
  out.centroids.resize(sums.size());
  for (size_t v = 0; v < sums.size(); ++v)
  {
    const Eigen::Vector3d c = sums[v] / counts[v];
    out.centroids[v].x = static_cast<float>(c.x());
    out.centroids[v].y = static_cast<float>(c.y());
    out.centroids[v].z = static_cast<float>(c.z());
  }
  out.centroids.width = static_cast<uint32_t>(out.centroids.size());
  out.centroids.height = 1;
}

bool findTable(const Cloud& cloud, const Cloud::Ptr& centroids, const Params& params, Result& r,
               std::vector<int>& plane_inliers)
{
  const size_t num_voxels = centroids->size();
  std::vector<int> remaining(num_voxels);
  std::iota(remaining.begin(), remaining.end(), 0);
  const size_t min_inliers = std::max<size_t>(size_t(params.min_plane_points),
                                              size_t(std::ceil(params.min_plane_fraction * float(num_voxels))));
  Eigen::Vector4f plane = Eigen::Vector4f::Zero();
  int walls = 0;
  float wall_tilt = 0.f;
  size_t best_rejected_size = 0;
  for (int attempt = 0; attempt < params.plane_attempts && remaining.size() >= min_inliers; ++attempt)
  {
    Eigen::VectorXf coeffs;
    std::vector<int> inliers;
    if (!fitPlane(centroids, remaining, params, coeffs, inliers))
      break;
    if (inliers.size() < min_inliers)
    {
      if (plane_inliers.empty())
        best_rejected_size = std::max(best_rejected_size, inliers.size());
      break;
    }
    Eigen::Vector4f c = coeffs.head<4>();
    const float tilt = orientUp(c, cloud, params);
    if (tilt > params.max_tilt)
    {
      ++walls;
      wall_tilt = walls == 1 ? tilt : std::min(wall_tilt, tilt);
      removeInliers(remaining, inliers, num_voxels);
      continue;
    }
    if (!plane_inliers.empty())
    {
      // Looking for a table above the floor: a horizontal plane higher up (along the normal) with enough inliers
      // replaces the one found; anything else ends the search.
      const float lift = -(c[3]) - -(plane[3]);
      if (tilt <= params.max_tilt && lift > 3.f * params.plane_distance &&
          float(inliers.size()) >= params.higher_plane_ratio * float(plane_inliers.size()))
      {
        plane = c;
        r.plane_tilt = tilt;
        plane_inliers = std::move(inliers);
      }
      break;
    }
    plane = c;
    r.plane_tilt = tilt;
    plane_inliers = inliers;
    if (params.higher_plane_ratio <= 0.f)
      break;
    // The largest horizontal plane may be the floor around the table: remove it and look once more.
    removeInliers(remaining, inliers, num_voxels);
  }
  if (plane_inliers.empty())
  {
    noTable(walls, wall_tilt, min_inliers, num_voxels, best_rejected_size, params, r);
    return false;
  }
  r.has_plane = true;
  r.plane = plane;
  r.plane_inliers = static_cast<uint32_t>(plane_inliers.size());
  return true;
}

TableFrame::TableFrame(const Eigen::Vector4f& plane, const Cloud& centroids, const std::vector<int>& plane_inliers,
                       const Params& params)
  : normal_(plane.head<3>())
  , offset_(plane[3])
  , min_height_(params.min_height)
  , max_height_(params.max_height)
  , margin_(params.table_margin)
{
  if (!params.within_table || plane_inliers.size() < 3)
    return;
  Cloud::Ptr flat(new Cloud);
  flat->reserve(plane_inliers.size());
  for (int i : plane_inliers)
  {
    const Eigen::Vector3f p = centroids[i].getVector3fMap();
    pcl::PointXYZ q;
    q.getVector3fMap() = p - height(p) * normal_;
    flat->push_back(q);
  }
  Cloud::Ptr hull(new Cloud);
  {
#if PCL_VERSION_COMPARE(<, 1, 12, 0)
    // Before 1.12 PCL used qhull's non-reentrant interface (one global state): one hull at a time.
    static std::mutex qhull_mutex;
    const std::lock_guard<std::mutex> lock(qhull_mutex);
#endif
    pcl::ConvexHull<pcl::PointXYZ> chull;
    chull.setDimension(2);
    chull.setInputCloud(flat);
    chull.reconstruct(*hull);
  }
  if (hull->size() < 3)
    return;
  grow(*hull);
  outline_ = hull;
}

/// Moves each vertex of the convex polygon out so that every edge lies table_margin further out (a mitred offset:
/// the same region as each edge's half-plane moved out).
void TableFrame::grow(Cloud& polygon) const
{
  const size_t m = polygon.size();
  std::vector<Eigen::Vector3f> v(m);
  for (size_t i = 0; i < m; ++i)
    v[i] = polygon[i].getVector3fMap();
  Eigen::Vector3f area = Eigen::Vector3f::Zero();
  for (size_t i = 0; i < m; ++i)
    area += v[i].cross(v[(i + 1) % m]);
  const float turn = area.dot(normal_) >= 0.f ? 1.f : -1.f;  // +1: counter-clockwise seen from above
  for (size_t i = 0; i < m; ++i)
  {
    const Eigen::Vector3f e_in = (v[i] - v[(i + m - 1) % m]).normalized();
    const Eigen::Vector3f e_out = (v[(i + 1) % m] - v[i]).normalized();
    // Outward normals of the edges into and out of vertex i.
    const Eigen::Vector3f n_in = turn * e_in.cross(normal_), n_out = turn * e_out.cross(normal_);
    const float c = 1.f + n_in.dot(n_out);
    const Eigen::Vector3f shift = margin_ * (n_in + n_out) / c;
    if (c > 1e-3f && shift.allFinite())
      polygon[i].getVector3fMap() = v[i] + shift;
  }
}

std::vector<int> TableFrame::candidates(const Cloud::ConstPtr& cloud, const std::vector<int>& indices) const
{
  // The height band first (cheap, and most points are the table's), the outline on what is left.
  pcl::IndicesPtr band(new std::vector<int>);
  for (int i : indices)
  {
    const float h = height((*cloud)[i].getVector3fMap());
    if (h > min_height_ && h <= max_height_)
      band->push_back(i);
  }
  if (!outline_ || band->empty())
    return *band;
  pcl::ExtractPolygonalPrismData<pcl::PointXYZ> prism;
  prism.setInputCloud(cloud);
  prism.setIndices(band);
  prism.setInputPlanarHull(outline_);
  prism.setHeightLimits(min_height_, max_height_);
  // The viewpoint orients the prism's plane: above the table.
  const Eigen::Vector3f above = (*outline_)[0].getVector3fMap() + normal_;
  prism.setViewPoint(above.x(), above.y(), above.z());
  pcl::PointIndices inside;
  prism.segment(inside);
  return std::vector<int>(inside.indices.begin(), inside.indices.end());
}

Clusters euclideanClusters(const Cloud::ConstPtr& cloud, float tolerance, int min_size, int max_size)
{
  Clusters out;
  if (cloud->empty())
    return out;
  // Every cluster is extracted, so that the rejected ones can be counted for the message.
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
  extraction.setClusterTolerance(tolerance);
  extraction.setMinClusterSize(1);
  extraction.setMaxClusterSize(static_cast<int>(cloud->size()));
  extraction.setInputCloud(cloud);
  std::vector<pcl::PointIndices> found;
  extraction.extract(found);
  for (auto& c : found)
  {
    const int size = static_cast<int>(c.indices.size());
    if (size < min_size || size > max_size)
    {
      (size < min_size ? out.too_small : out.too_large)++;
      out.largest_rejected = std::max(out.largest_rejected, size);
      continue;
    }
    out.clusters.emplace_back(c.indices.begin(), c.indices.end());
  }
  return out;
}

bool objectClusters(const Cloud::ConstPtr& centroids, const TableFrame& table, const Params& params, Result& r,
                    Cloud::Ptr& cand, std::vector<int>& cand_voxel, std::vector<std::vector<int>>& clusters)
{
  std::vector<int> all(centroids->size());
  std::iota(all.begin(), all.end(), 0);
  cand_voxel = table.candidates(centroids, all);
  for (int i : cand_voxel)
    cand->push_back((*centroids)[i]);
  if (cand->empty())
  {
    r.status = Status::kNoObject;
    r.message = format("NO_OBJECT: table found (%u points), nothing %.3f to %.3f m above it%s", r.plane_inliers,
                       params.min_height, params.max_height, params.within_table ? " over it" : "");
    return false;
  }
  Clusters found = euclideanClusters(cand, params.cluster_tolerance, params.min_cluster_size, params.max_cluster_size);
  int tall = 0;
  for (auto& c : found.clusters)
  {
    float top = -std::numeric_limits<float>::infinity();
    for (int i : c)
      top = std::max(top, table.height((*cand)[i].getVector3fMap()));
    if (top > params.max_height - params.plane_distance)
      ++tall;
    else
      clusters.push_back(std::move(c));
  }
  r.num_clusters = static_cast<uint32_t>(clusters.size());
  if (!clusters.empty())
    return true;
  r.status = Status::kNoObject;
  r.message = tall > 0 ? format(
                             "NO_OBJECT: the %d cluster(s) above the table reach max_height %.3f m (background, not "
                             "an object on the table)",
                             tall, params.max_height)
                       : format(
                             "NO_OBJECT: %zu points above the table form %d cluster(s) smaller than "
                             "min_cluster_size %d and %d larger than max_cluster_size %d (largest rejected %d)",
                             cand->size(), found.too_small, params.min_cluster_size, found.too_large,
                             params.max_cluster_size, found.largest_rejected);
  return false;
}

size_t pickCluster(const std::vector<std::vector<int>>& clusters, const Cloud& cand, const Params& params)
{
  size_t best = 0;
  if (params.use_target_point)
  {
    float best_d2 = std::numeric_limits<float>::infinity();
    for (size_t c = 0; c < clusters.size(); ++c)
      for (int i : clusters[c])
      {
        const float d2 = (cand[i].getVector3fMap() - params.target_point).squaredNorm();
        if (d2 < best_d2)
        {
          best_d2 = d2;
          best = c;
        }
      }
    return best;
  }
  for (size_t c = 1; c < clusters.size(); ++c)
    if (clusters[c].size() > clusters[best].size())
      best = c;
  return best;
}
}  // namespace steps
}  // namespace object_size
