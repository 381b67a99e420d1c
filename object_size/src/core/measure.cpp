/**
 * @file measure.cpp
 * @brief Steps 6 to 11 of ObjectSizeEstimator (steps.h): outliers, smoothing, axes, extents, the outline correction,
 * the cut-off flag.
 */
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/kdtree/kdtree_flann.h>

#include "object_size/steps.h"

namespace object_size
{
namespace steps
{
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

void planeBasis(const Eigen::Vector3f& n, Eigen::Vector3f& u, Eigen::Vector3f& v)
{
  const Eigen::Vector3f a = std::abs(n.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  u = (a - a.dot(n) * n).normalized();
  v = n.cross(u);
}

std::vector<char> statisticalInliers(const Cloud::ConstPtr& cloud, int k, float stddev_mul)
{
  const size_t n = cloud->size();
  std::vector<char> keep(n, 1);
  const int kk = std::min<int>(k, static_cast<int>(n) - 1);
  if (kk < 1)
    return keep;
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(cloud);
  sor.setMeanK(kk);
  sor.setStddevMulThresh(stddev_mul);
  std::vector<int> inliers;
  sor.filter(inliers);
  std::fill(keep.begin(), keep.end(), 0);
  for (int i : inliers)
    keep[i] = 1;
  return keep;
}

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
}  // namespace steps
}  // namespace object_size
