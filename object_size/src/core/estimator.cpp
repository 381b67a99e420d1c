/**
 * @file estimator.cpp
 * @brief ObjectSizeEstimator: crop, voxels, RANSAC table, object clusters, measurement (METHOD.md section 7).
 */
#include "object_size/estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

namespace object_size
{
namespace
{
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// Coordinates beyond this are treated as invalid: no depth sensor measures a kilometre, and it keeps voxel keys in
// 21 bits per axis for leaves down to 1 mm.
constexpr float kMaxCoordinate = 1000.f;
constexpr int64_t kKeyOffset = int64_t(1) << 20;
constexpr uint64_t kKeyMask = (uint64_t(1) << 21) - 1;
constexpr uint64_t kEmptyKey = ~uint64_t(0);

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...)
{
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, args);
  va_end(args);
  return buf;
}

/// Voxel centroids of a point subset, and which voxel each point went to. The grid is anchored at the origin, so a
/// subset of the points falls into the same voxels as in the whole cloud.
struct Voxels
{
  Cloud centroids;
  std::vector<int> voxel_of;  // per entry of the input index list
};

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

/// Value at fraction f of the sorted values (linear between neighbours); values is reordered.
float percentile(std::vector<float>& values, float f)
{
  if (values.empty())
    return 0.f;
  const double pos = std::clamp(double(f), 0.0, 1.0) * double(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  std::nth_element(values.begin(), values.begin() + lo, values.end());
  const float v_lo = values[lo];
  if (lo + 1 >= values.size())
    return v_lo;
  const float v_hi = *std::min_element(values.begin() + lo + 1, values.end());
  return v_lo + static_cast<float>(pos - double(lo)) * (v_hi - v_lo);
}

/// Ends of the extent of values between the low and high percentiles. With extrapolation, each end is continued to
/// 0 % (100 %) along the slope of the quantile function over the next extent_span: a uniform spread (a flat face
/// seen from above) then gives its full extent instead of 98 % of it, while a dense rim (a side face) barely moves.
void extent(std::vector<float>& values, const Params& params, float& lo, float& hi)
{
  lo = percentile(values, params.extent_low);
  hi = percentile(values, params.extent_high);
  if (params.extent_span <= 0.f)
    return;
  const float span = params.extent_span;
  const float lo_in = percentile(values, std::min(0.5f, params.extent_low + span));
  const float hi_in = percentile(values, std::max(0.5f, params.extent_high - span));
  lo -= (lo_in - lo) * params.extent_low / span;
  hi += (hi - hi_in) * (1.f - params.extent_high) / span;
}

/// An orthonormal basis (u, v) of the plane with normal n, u x v = n.
void planeBasis(const Eigen::Vector3f& n, Eigen::Vector3f& u, Eigen::Vector3f& v)
{
  const Eigen::Vector3f a = std::abs(n.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  u = (a - a.dot(n) * n).normalized();
  v = n.cross(u);
}

float cross2(const Eigen::Vector2f& o, const Eigen::Vector2f& a, const Eigen::Vector2f& b)
{
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

/// Counter-clockwise convex hull (Andrew's monotone chain); points is reordered.
std::vector<Eigen::Vector2f> convexHull(std::vector<Eigen::Vector2f>& points)
{
  std::sort(points.begin(), points.end(),
            [](const Eigen::Vector2f& a, const Eigen::Vector2f& b)
            { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::vector<Eigen::Vector2f> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i)
  {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], points[i]) <= 0.f)
      --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, t = k + 1; i-- > 0;)
  {
    while (k >= t && cross2(hull[k - 2], hull[k - 1], points[i]) <= 0.f)
      --k;
    hull[k++] = points[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

/// Inside the hull grown by margin along each edge's outward normal. Fewer than 3 vertices: everything is inside.
struct HullTest
{
  std::vector<Eigen::Vector2f> a;       // edge starts
  std::vector<Eigen::Vector2f> normal;  // unit inward normals
  float margin = 0.f;

  HullTest(const std::vector<Eigen::Vector2f>& hull, float grow) : margin(grow)
  {
    if (hull.size() < 3)
      return;
    for (size_t i = 0; i < hull.size(); ++i)
    {
      const Eigen::Vector2f e = hull[(i + 1) % hull.size()] - hull[i];
      const float len = e.norm();
      if (len <= 0.f)
        continue;
      a.push_back(hull[i]);
      normal.emplace_back(-e.y() / len, e.x() / len);
    }
  }
  bool inside(const Eigen::Vector2f& p) const
  {
    for (size_t i = 0; i < a.size(); ++i)
      if (normal[i].dot(p - a[i]) < -margin)
        return false;
    return true;
  }
};

/// Statistical outlier removal: keep[i] = mean distance to the k nearest is within mean + stddev_mul x stddev.
std::vector<char> statisticalInliers(const Cloud::ConstPtr& cloud, int k, float stddev_mul)
{
  const size_t n = cloud->size();
  std::vector<char> keep(n, 1);
  const int kk = std::min<int>(k, static_cast<int>(n) - 1);
  if (kk < 1)
    return keep;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<int> nn(kk + 1);
  std::vector<float> d2(kk + 1);
  std::vector<double> mean_dist(n, 0.0);
  for (size_t i = 0; i < n; ++i)
  {
    const int found = tree.nearestKSearch((*cloud)[i], kk + 1, nn, d2);
    double sum = 0.0;
    // The first hit is the point itself.
    for (int j = 1; j < found; ++j)
      sum += std::sqrt(double(d2[j]));
    mean_dist[i] = found > 1 ? sum / (found - 1) : 0.0;
  }
  double mean = 0.0, sq = 0.0;
  for (double m : mean_dist)
  {
    mean += m;
    sq += m * m;
  }
  mean /= double(n);
  const double stddev = std::sqrt(std::max(0.0, sq / double(n) - mean * mean));
  const double limit = mean + stddev_mul * stddev;
  for (size_t i = 0; i < n; ++i)
    keep[i] = mean_dist[i] <= limit;
  return keep;
}

/// Moves each point onto the plane fitted to its k nearest neighbours: removes the sensor noise across the surface
/// (which biases every extreme outwards) while keeping the point's place along it.
void smoothOntoLocalPlanes(std::vector<Eigen::Vector3f>& pts, int k)
{
  const int n = static_cast<int>(pts.size());
  const int kk = std::min(k, n);
  if (kk < 4)
    return;
  Cloud::Ptr cloud(new Cloud);
  cloud->resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i)
    (*cloud)[i].getVector3fMap() = pts[i];
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<int> nn(kk);
  std::vector<float> d2(kk);
  for (int i = 0; i < n; ++i)
  {
    const int found = tree.nearestKSearch((*cloud)[i], kk, nn, d2);
    if (found < 4)
      continue;
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (int j = 0; j < found; ++j)
      mean += (*cloud)[nn[j]].getVector3fMap();
    mean /= float(found);
    Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
    for (int j = 0; j < found; ++j)
    {
      const Eigen::Vector3f e = (*cloud)[nn[j]].getVector3fMap() - mean;
      cov += e * e.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig;
    eig.computeDirect(cov);
    const Eigen::Vector3f normal = eig.eigenvectors().col(0);
    if (normal.allFinite())
      pts[i] -= normal.dot(pts[i] - mean) * normal;
  }
}

/// Euclidean clusters by breadth-first search over radius neighbours.
std::vector<std::vector<int>> euclideanClusters(const Cloud::ConstPtr& cloud, float tolerance, int min_size,
                                                int max_size, int& rejected_small, int& rejected_large,
                                                int& largest_rejected)
{
  std::vector<std::vector<int>> clusters;
  rejected_small = rejected_large = largest_rejected = 0;
  if (cloud->empty())
    return clusters;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<char> seen(cloud->size(), 0);
  std::vector<int> nn;
  std::vector<float> d2;
  for (size_t seed = 0; seed < cloud->size(); ++seed)
  {
    if (seen[seed])
      continue;
    std::vector<int> cluster{ static_cast<int>(seed) };
    seen[seed] = 1;
    for (size_t q = 0; q < cluster.size(); ++q)
    {
      tree.radiusSearch((*cloud)[cluster[q]], tolerance, nn, d2);
      for (int j : nn)
        if (!seen[j])
        {
          seen[j] = 1;
          cluster.push_back(j);
        }
    }
    const int size = static_cast<int>(cluster.size());
    if (size < min_size || size > max_size)
    {
      (size < min_size ? rejected_small : rejected_large)++;
      largest_rejected = std::max(largest_rejected, size);
      continue;
    }
    clusters.push_back(std::move(cluster));
  }
  return clusters;
}

/// The points of @p indices in the height band above the table, the outliers among them dropped (judged on voxel
/// centroids: a regular density, and cheap): the points to measure (raw, or the centroids) and in @p kept which
/// entries of @p indices they come from.
std::vector<Eigen::Vector3f> bandPoints(const Cloud& cloud, const std::vector<int>& indices,
                                        const Eigen::Vector4f& plane, const Params& params, std::vector<int>& kept)
{
  const Eigen::Vector3f n = plane.head<3>();
  const float d = plane[3];
  std::vector<int> band;
  band.reserve(indices.size());
  for (int i : indices)
  {
    const float h = n.dot(cloud[i].getVector3fMap()) + d;
    if (h > params.min_height && h <= params.max_height)
      band.push_back(i);
  }
  Voxels vox;
  voxelise(cloud, band, params.voxel_leaf, vox);
  std::vector<char> keep_voxel(vox.centroids.size(), 1);
  if (params.outlier_filter && vox.centroids.size() > 3)
  {
    Cloud::Ptr centroids(new Cloud(vox.centroids));
    keep_voxel = statisticalInliers(centroids, params.outlier_neighbours, params.outlier_stddev);
  }
  std::vector<Eigen::Vector3f> pts;
  kept.clear();
  for (size_t i = 0; i < band.size(); ++i)
    if (keep_voxel[vox.voxel_of[i]])
    {
      if (params.full_resolution)
        pts.push_back(cloud[band[i]].getVector3fMap());
      kept.push_back(band[i]);
    }
  if (!params.full_resolution)
    for (size_t v = 0; v < vox.centroids.size(); ++v)
      if (keep_voxel[v])
        pts.push_back(vox.centroids[v].getVector3fMap());
  return pts;
}

/// The footprint in the plane: the principal axis @p e1 (unit, in-plane coordinates) of the points @p q, their mean.
void principalAxis(const std::vector<Eigen::Vector2f>& q, Eigen::Vector2f& mean, Eigen::Vector2f& e1)
{
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& p : q)
    sum += p.cast<double>();
  const Eigen::Vector2d centre = sum / double(q.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : q)
  {
    const Eigen::Vector2d e = p.cast<double>() - centre;
    cov += e * e.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov / double(q.size()));
  // Eigenvalues ascend: the last vector is the principal axis (largest singular value of the centred points).
  e1 = eig.eigenvectors().col(1).cast<float>().normalized();
  if (!e1.allFinite())
    e1 = Eigen::Vector2f::UnitX();
  mean = centre.cast<float>();
}

/// Length and width along and across @p e1 from @p c, and the footprint's centre offsets (cs, ct) along them.
void footprint(const std::vector<Eigen::Vector2f>& q, const Eigen::Vector2f& c, const Eigen::Vector2f& e1,
               const Eigen::Vector2f& e2, const Params& params, float& length, float& width, float& cs, float& ct)
{
  std::vector<float> s(q.size()), t(q.size());
  for (size_t i = 0; i < q.size(); ++i)
  {
    s[i] = (q[i] - c).dot(e1);
    t[i] = (q[i] - c).dot(e2);
  }
  if (params.method == Method::kExtent)
  {
    float s_lo, s_hi, t_lo, t_hi;
    extent(s, params, s_lo, s_hi);
    extent(t, params, t_lo, t_hi);
    length = s_hi - s_lo;
    width = t_hi - t_lo;
    cs = 0.5f * (s_lo + s_hi);
    ct = 0.5f * (t_lo + t_hi);
    return;
  }
  for (auto& x : s)
    x = std::abs(x);
  for (auto& x : t)
    x = std::abs(x);
  length = 2.f * percentile(s, params.paper_percentile);
  width = 2.f * percentile(t, params.paper_percentile);
  cs = ct = 0.f;
}

/// The measuring steps shared by estimate() and measure(): height band, outlier filter, projection, axes, extents,
/// pose. kept returns which entries of indices were measured.
bool measurePoints(const Cloud& cloud, const std::vector<int>& indices, const Eigen::Vector4f& plane,
                   const Params& params, Result& r, std::vector<int>& kept)
{
  std::vector<Eigen::Vector3f> pts = bandPoints(cloud, indices, plane, params, kept);
  if (pts.size() < 3)
  {
    r.status = Status::kNoObject;
    r.message = format("NO_OBJECT: %zu points between %.3f and %.3f m above the table after the outlier filter",
                       pts.size(), params.min_height, params.max_height);
    return false;
  }
  if (params.smooth_neighbours > 0)
    smoothOntoLocalPlanes(pts, params.smooth_neighbours);
  const Eigen::Vector3f n = plane.head<3>();
  const float d = plane[3];
  Eigen::Vector3f u, v;
  planeBasis(n, u, v);
  const size_t m = pts.size();
  std::vector<Eigen::Vector2f> q(m);
  std::vector<float> heights(m);
  for (size_t i = 0; i < m; ++i)
  {
    // Projecting on the plane only removes the normal component, so these are the projection's coordinates.
    q[i] = Eigen::Vector2f(pts[i].dot(u), pts[i].dot(v));
    heights[i] = n.dot(pts[i]) + d;
  }
  Eigen::Vector2f c, e1;
  principalAxis(q, c, e1);
  Eigen::Vector2f e2(-e1.y(), e1.x());
  float length, width, cs, ct;
  footprint(q, c, e1, e2, params, length, width, cs, ct);
  // Length is the longer side: with a near-square footprint the variance can favour the other axis.
  if (width > length)
  {
    std::swap(length, width);
    std::swap(cs, ct);
    const Eigen::Vector2f old_e1 = e1;
    e1 = e2;
    e2 = -old_e1;
  }
  const Eigen::Vector2f centre2 = c + cs * e1 + ct * e2;
  const float height = params.height_percentile >= 1.f ? *std::max_element(heights.begin(), heights.end())
                                                       : percentile(heights, params.height_percentile);
  Eigen::Vector3f x_axis = (e1.x() * u + e1.y() * v).normalized();
  // Deterministic sign: x points along +x of the cloud frame (else +y) so repeated estimates agree.
  if (x_axis.x() < -1e-3f || (std::abs(x_axis.x()) <= 1e-3f && x_axis.y() < 0.f))
    x_axis = -x_axis;
  r.axes.col(0) = x_axis;
  r.axes.col(2) = n;
  r.axes.col(1) = n.cross(x_axis);
  r.orientation = Eigen::Quaternionf(r.axes).normalized();
  r.length = length;
  r.width = width;
  r.height = height;
  // The plane point with in-plane coordinates centre2 is centre2.x u + centre2.y v - d n.
  r.position = centre2.x() * u + centre2.y() * v - d * n + 0.5f * height * n;
  r.num_points = static_cast<uint32_t>(m);
  r.status = Status::kOk;
  return true;
}

template <typename PointT>
Cloud::Ptr toXyz(const pcl::PointCloud<PointT>& in)
{
  Cloud::Ptr out(new Cloud);
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i)
  {
    (*out)[i].x = in[i].x;
    (*out)[i].y = in[i].y;
    (*out)[i].z = in[i].z;
  }
  out->width = in.width;
  out->height = in.height;
  if (size_t(out->width) * out->height != out->size())
  {
    out->width = static_cast<uint32_t>(out->size());
    out->height = 1;
  }
  out->is_dense = in.is_dense;
  out->sensor_origin_ = in.sensor_origin_;
  out->sensor_orientation_ = in.sensor_orientation_;
  return out;
}
}  // namespace

const char* toString(Status status)
{
  switch (status)
  {
    case Status::kOk:
      return "OK";
    case Status::kEmptyCloud:
      return "EMPTY_CLOUD";
    case Status::kNoValidPoints:
      return "NO_VALID_POINTS";
    case Status::kNoPlane:
      return "NO_PLANE";
    case Status::kPlaneNotHorizontal:
      return "PLANE_NOT_HORIZONTAL";
    case Status::kNoObject:
      return "NO_OBJECT";
    case Status::kObjectAtEdge:
      return "OBJECT_AT_EDGE";
    case Status::kInvalidParams:
      return "INVALID_PARAMS";
  }
  return "UNKNOWN";
}

std::string Params::validate() const
{
  auto bad = [](const char* what) { return std::string(what); };
  if (workspace_min.hasNaN())
    return bad("workspace_min must not be NaN");
  if (workspace_max.hasNaN())
    return bad("workspace_max must not be NaN");
  if ((workspace_min.array() >= workspace_max.array()).any())
    return bad("workspace_min must be below workspace_max on every axis");
  if (!(voxel_leaf == 0.f || (voxel_leaf >= 0.001f && voxel_leaf <= 0.1f)))
    return bad("voxel_leaf must be 0 (off) or in [0.001, 0.1] m");
  if (!(plane_distance > 0.f && plane_distance <= 0.1f))
    return bad("plane_distance must be in (0, 0.1] m");
  if (plane_max_iterations < 1)
    return bad("plane_max_iterations must be >= 1");
  if (plane_attempts < 1)
    return bad("plane_attempts must be >= 1");
  if (min_plane_points < 3)
    return bad("min_plane_points must be >= 3");
  if (!(min_plane_fraction >= 0.f && min_plane_fraction <= 1.f))
    return bad("min_plane_fraction must be in [0, 1]");
  if (!auto_up && !(up.allFinite() && up.norm() > 1e-6f))
    return bad("up must be a finite non-zero vector (or set auto_up)");
  if (!(max_tilt > 0.f && max_tilt <= float(M_PI / 2 + 1e-6)))
    return bad("max_tilt must be in (0, pi/2] rad");
  if (!(edge_pixels <= 10.f))
    return bad("edge_pixels must be <= 10 px (0 or negative = no correction)");
  if (!(higher_plane_ratio >= 0.f && higher_plane_ratio <= 1.f))
    return bad("higher_plane_ratio must be in [0, 1]");
  if (!(min_height >= 0.f && min_height < max_height))
    return bad("min_height must be in [0, max_height)");
  if (!std::isfinite(max_height))
    return bad("max_height must be finite");
  if (!(table_margin >= 0.f && std::isfinite(table_margin)))
    return bad("table_margin must be >= 0 m");
  if (!(cluster_tolerance > 0.f && cluster_tolerance <= 1.f))
    return bad("cluster_tolerance must be in (0, 1] m");
  if (min_cluster_size < 1)
    return bad("min_cluster_size must be >= 1");
  if (max_cluster_size < min_cluster_size)
    return bad("max_cluster_size must be >= min_cluster_size");
  if (use_target_point && !target_point.allFinite())
    return bad("target_point must be finite when use_target_point is set");
  if (outlier_neighbours < 1)
    return bad("outlier_neighbours must be >= 1");
  if (!(outlier_stddev > 0.f))
    return bad("outlier_stddev must be > 0");
  if (!(extent_low >= 0.f && extent_low < 0.5f))
    return bad("extent_low must be in [0, 0.5)");
  if (!(extent_high > extent_low && extent_high <= 1.f))
    return bad("extent_high must be in (extent_low, 1]");
  if (!(extent_span >= 0.f && extent_span <= 0.2f))
    return bad("extent_span must be in [0, 0.2] (0 = no extrapolation)");
  if (smooth_neighbours < 0 || smooth_neighbours > 100)
    return bad("smooth_neighbours must be in [0, 100] (0 = off)");
  if (!(paper_percentile > 0.f && paper_percentile <= 1.f))
    return bad("paper_percentile must be in (0, 1]");
  if (!(height_percentile > 0.f && height_percentile <= 1.f))
    return bad("height_percentile must be in (0, 1]");
  if (!(edge_margin >= 0.f))
    return bad("edge_margin must be >= 0 m");
  if (image_border < 0)
    return bad("image_border must be >= 0 px");
  return std::string();
}

std::string checkXyzFields(const std::vector<std::string>& field_names)
{
  std::string missing, has;
  for (const char* f : { "x", "y", "z" })
    if (std::find(field_names.begin(), field_names.end(), f) == field_names.end())
      missing += (missing.empty() ? "" : ", ") + std::string(f);
  if (missing.empty())
    return missing;
  for (const auto& f : field_names)
    has += (has.empty() ? "" : ", ") + f;
  return "missing field(s) " + missing + " (has: " + (has.empty() ? "none" : has) + ")";
}

ObjectSizeEstimator::ObjectSizeEstimator(const Params& params)
{
  const std::string error = setParams(params);
  if (!error.empty())
    throw std::invalid_argument("object_size: " + error);
}

std::string ObjectSizeEstimator::setParams(const Params& params)
{
  std::string error = params.validate();
  if (error.empty())
  {
    params_ = params;
    if (!params_.auto_up)
      params_.up.normalize();
  }
  return error;
}

Result ObjectSizeEstimator::estimate(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud) const
{
  if (!cloud || cloud->empty())
  {
    Result r;
    r.status = Status::kEmptyCloud;
    r.message = cloud ? "EMPTY_CLOUD: the cloud has no points" : "EMPTY_CLOUD: null cloud";
    return r;
  }
  return run(*cloud);
}

Result ObjectSizeEstimator::estimate(const pcl::PointCloud<pcl::PointXYZRGB>::ConstPtr& cloud) const
{
  if (!cloud || cloud->empty())
    return estimate(Cloud::ConstPtr());
  return run(*toXyz(*cloud));
}

Result ObjectSizeEstimator::estimate(const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud) const
{
  if (!cloud || cloud->empty())
    return estimate(Cloud::ConstPtr());
  return run(*toXyz(*cloud));
}

Result ObjectSizeEstimator::measure(const pcl::PointCloud<pcl::PointXYZ>& object, const Eigen::Vector4f& plane) const
{
  Result r;
  const float norm = plane.head<3>().norm();
  if (!plane.allFinite() || norm < 1e-6f)
  {
    r.status = Status::kNoPlane;
    r.message = "NO_PLANE: the given plane has no finite normal";
    return r;
  }
  r.has_plane = true;
  r.plane = plane / norm;
  std::vector<int> indices;
  indices.reserve(object.size());
  for (size_t i = 0; i < object.size(); ++i)
  {
    const auto& p = object[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::abs(p.x) < kMaxCoordinate &&
        std::abs(p.y) < kMaxCoordinate && std::abs(p.z) < kMaxCoordinate)
      indices.push_back(static_cast<int>(i));
  }
  std::vector<int> kept;
  if (measurePoints(object, indices, r.plane, params_, r, kept))
    r.message = format("OK: %.3f x %.3f x %.3f m from %u points", r.length, r.width, r.height, r.num_points);
  return r;
}

namespace
{
/// Step 1: the finite points inside the workspace box; false with the status when there are none.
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

/// Step 3: the table, the largest plane within max_tilt of up. Tilted planes (walls) are removed and RANSAC rerun;
/// a horizontal plane above it with at least higher_plane_ratio of its inliers is the table instead (the floor).
/// False with the status when there is no table.
bool findTable(const Cloud& cloud, const Cloud::Ptr& centroids, const Params& params, Result& r,
               std::vector<int>& plane_inliers)
{
  const size_t num_voxels = centroids->size();
  std::vector<int> remaining(num_voxels);
  for (size_t i = 0; i < num_voxels; ++i)
    remaining[i] = static_cast<int>(i);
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
    if (walls > 0)
    {
      r.status = Status::kPlaneNotHorizontal;
      r.message = format(
          "PLANE_NOT_HORIZONTAL: %d plane(s) found, the least tilted %.1f deg from up (max_tilt %.1f "
          "deg); a wall? check up/max_tilt",
          walls, wall_tilt * 180.0 / M_PI, params.max_tilt * 180.0 / M_PI);
      return false;
    }
    r.status = Status::kNoPlane;
    r.message = format(
        "NO_PLANE: no plane with %zu inliers (min_plane_points %d, min_plane_fraction %.2f of %zu "
        "points); best %zu",
        min_inliers, params.min_plane_points, params.min_plane_fraction, num_voxels, best_rejected_size);
    return false;
  }
  r.has_plane = true;
  r.plane = plane;
  r.plane_inliers = static_cast<uint32_t>(plane_inliers.size());
  return true;
}

/// Step 4: the table's frame (normal, offset, in-plane basis) and outline: what counts as an object candidate.
struct TableFrame
{
  TableFrame(const Eigen::Vector4f& plane, const Cloud& centroids, const std::vector<int>& plane_inliers,
             const Params& p)
    : n(plane.head<3>()), d(plane[3]), params(p), hull(outline(centroids, plane_inliers), p.table_margin)
  {
  }

  std::vector<Eigen::Vector2f> outline(const Cloud& centroids, const std::vector<int>& plane_inliers)
  {
    planeBasis(n, u, v);
    std::vector<Eigen::Vector2f> table2;
    if (!params.within_table)
      return table2;
    table2.reserve(plane_inliers.size());
    for (int i : plane_inliers)
    {
      const Eigen::Vector3f p = centroids[i].getVector3fMap();
      table2.emplace_back(p.dot(u), p.dot(v));
    }
    return convexHull(table2);
  }

  float height(const Eigen::Vector3f& p) const { return n.dot(p) + d; }

  /// In the height band above the table and over it (within_table).
  bool candidate(const Eigen::Vector3f& p) const
  {
    const float h = height(p);
    return h > params.min_height && h <= params.max_height && hull.inside(Eigen::Vector2f(p.dot(u), p.dot(v)));
  }

  Eigen::Vector3f n;
  float d;
  Eigen::Vector3f u, v;
  const Params& params;
  HullTest hull;
};

/// Step 5: the candidate voxels and their clusters, those reaching the top of the band dropped (a wall, a person,
/// the arm: they go on above it). False with the status when no cluster is left.
bool objectClusters(const Cloud& centroids, const TableFrame& table, const Params& params, Result& r, Cloud::Ptr& cand,
                    std::vector<int>& cand_voxel, std::vector<std::vector<int>>& clusters)
{
  for (size_t i = 0; i < centroids.size(); ++i)
    if (table.candidate(centroids[i].getVector3fMap()))
    {
      cand->push_back(centroids[i]);
      cand_voxel.push_back(static_cast<int>(i));
    }
  if (cand->empty())
  {
    r.status = Status::kNoObject;
    r.message = format("NO_OBJECT: table found (%u points), nothing %.3f to %.3f m above it%s", r.plane_inliers,
                       params.min_height, params.max_height, params.within_table ? " over it" : "");
    return false;
  }
  int small = 0, large = 0, largest_rejected = 0;
  auto all_clusters = euclideanClusters(cand, params.cluster_tolerance, params.min_cluster_size,
                                        params.max_cluster_size, small, large, largest_rejected);
  int tall = 0;
  for (auto& c : all_clusters)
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
  r.message = tall > 0
                  ? format(
                        "NO_OBJECT: the %d cluster(s) above the table reach max_height %.3f m (background, not "
                        "an object on the table)",
                        tall, params.max_height)
                  : format(
                        "NO_OBJECT: %zu points above the table form %d cluster(s) smaller than "
                        "min_cluster_size %d and %d larger than max_cluster_size %d (largest rejected %d)",
                        cand->size(), small, params.min_cluster_size, large, params.max_cluster_size, largest_rejected);
  return false;
}

/// Step 6: the target cluster: the one nearest target_point, or the largest.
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

/// Step 7b: depth cameras invalidate the pixels on both sides of a depth jump: the object comes out edge_pixels
/// short at each end of its length and width (the extent's extrapolated ends already make up for pixel-centre
/// sampling). The pixel's footprint is the median distance between adjacent object pixels on faces facing up.
void correctOutline(const Cloud& cloud, const Eigen::Vector4f& plane, const Params& params, Result& r)
{
  std::vector<char> mine(cloud.size(), 0);
  for (int i : r.object_indices)
    mine[i] = 1;
  // Only steps along surfaces facing up (top faces): a side face seen obliquely has longer steps.
  std::vector<float> steps;
  const int w = int(cloud.width);
  const Eigen::Vector3f up_n = plane.head<3>();
  const auto add = [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b)
  {
    const Eigen::Vector3f step = b - a;
    const float len = step.norm();
    if (len > 0.f && std::abs(step.dot(up_n)) < 0.3f * len)
      steps.push_back(len);
  };
  for (int i : r.object_indices)
  {
    const Eigen::Vector3f p = cloud[i].getVector3fMap();
    if ((i % w) + 1 < w && mine[i + 1])
      add(p, cloud[i + 1].getVector3fMap());
    if (i + w < int(cloud.size()) && mine[i + w])
      add(p, cloud[i + w].getVector3fMap());
  }
  if (steps.size() >= 10)
  {
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    r.pixel_footprint = steps[steps.size() / 2];
    r.edge_correction = 2.f * params.edge_pixels * r.pixel_footprint;
    r.length += r.edge_correction;
    r.width += r.edge_correction;
  }
}

/// Step 8: a cut-off object lies near a finite face of the workspace box, or the image border; the status and the
/// summary message.
void flagCutOff(const Cloud& cloud, bool organised, const Params& params, Result& r)
{
  for (int i : r.object_indices)
  {
    const Eigen::Vector3f p = cloud[i].getVector3fMap();
    for (int a = 0; a < 3; ++a)
      if ((std::isfinite(params.workspace_min[a]) && p[a] - params.workspace_min[a] < params.edge_margin) ||
          (std::isfinite(params.workspace_max[a]) && params.workspace_max[a] - p[a] < params.edge_margin))
        r.at_workspace_edge = true;
    if (organised)
    {
      const int col = i % int(cloud.width), row = i / int(cloud.width);
      if (col < params.image_border || row < params.image_border || col >= int(cloud.width) - params.image_border ||
          row >= int(cloud.height) - params.image_border)
        r.at_image_border = true;
    }
  }
  const std::string summary = format("%.3f x %.3f x %.3f m from %u points (%u cluster(s), table %u points)", r.length,
                                     r.width, r.height, r.num_points, r.num_clusters, r.plane_inliers);
  if (r.at_workspace_edge || r.at_image_border)
  {
    r.status = Status::kObjectAtEdge;
    r.message = std::string("OBJECT_AT_EDGE: the cluster touches the ") + (r.at_workspace_edge ? "workspace box" : "") +
                (r.at_workspace_edge && r.at_image_border ? " and the " : "") +
                (r.at_image_border ? "image border" : "") + " and may be cut off; " + summary;
  }
  else
  {
    r.status = Status::kOk;
    r.message = "OK: " + summary;
  }
}
}  // namespace

Result ObjectSizeEstimator::run(const pcl::PointCloud<pcl::PointXYZ>& cloud) const
{
  const Params& params = params_;
  Result r;
  const bool organised = cloud.height > 1 && size_t(cloud.width) * cloud.height == cloud.size();
  std::vector<int> valid;
  if (!cropToWorkspace(cloud, params, valid, r))
    return r;
  // 2. Voxels for segmentation.
  Voxels vox;
  voxelise(cloud, valid, params.voxel_leaf, vox);
  Cloud::Ptr centroids(new Cloud);
  centroids->swap(vox.centroids);
  std::vector<int> plane_inliers;
  if (!findTable(cloud, centroids, params, r, plane_inliers))
    return r;
  const TableFrame table(r.plane, *centroids, plane_inliers, params);
  for (int i : valid)
    if (std::abs(table.height(cloud[i].getVector3fMap())) <= params.plane_distance)
      r.table_indices.push_back(i);
  Cloud::Ptr cand(new Cloud);
  std::vector<int> cand_voxel;
  std::vector<std::vector<int>> clusters;
  if (!objectClusters(*centroids, table, params, r, cand, cand_voxel, clusters))
    return r;
  const size_t best = pickCluster(clusters, *cand, params);
  // 7. Raw points of the cluster's voxels that are themselves in the band (voxels straddle the min_height line).
  std::vector<char> in_cluster(centroids->size(), 0);
  for (int i : clusters[best])
    in_cluster[cand_voxel[i]] = 1;
  std::vector<int> object;
  for (size_t k = 0; k < valid.size(); ++k)
    if (in_cluster[vox.voxel_of[k]] && table.candidate(cloud[valid[k]].getVector3fMap()))
      object.push_back(valid[k]);
  const Eigen::Vector4f plane = r.plane;
  if (!measurePoints(cloud, object, plane, params, r, r.object_indices))
    return r;
  if (organised && params.edge_pixels > 0.f && !r.object_indices.empty())
    correctOutline(cloud, plane, params, r);
  flagCutOff(cloud, organised, params, r);
  return r;
}
}  // namespace object_size
