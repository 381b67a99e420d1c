/**
 * @file estimator.cpp
 * @brief ObjectSizeEstimator: its settings, the input checks, and the steps of steps.h chained (METHOD.md section 7).
 */
#include "object_size/estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

#include "object_size/steps.h"

namespace object_size
{
namespace
{
using steps::Cloud;
using steps::format;
using steps::kMaxCoordinate;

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

std::string steps::format(const char* fmt, ...)
{
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, args);
  va_end(args);
  return buf;
}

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
  return run(cloud);
}

Result ObjectSizeEstimator::estimate(const pcl::PointCloud<pcl::PointXYZRGB>::ConstPtr& cloud) const
{
  if (!cloud || cloud->empty())
    return estimate(Cloud::ConstPtr());
  return run(toXyz(*cloud));
}

Result ObjectSizeEstimator::estimate(const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud) const
{
  if (!cloud || cloud->empty())
    return estimate(Cloud::ConstPtr());
  return run(toXyz(*cloud));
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
  if (steps::measurePoints(object, indices, r.plane, params_, r, kept))
    r.message = format("OK: %.3f x %.3f x %.3f m from %u points", r.length, r.width, r.height, r.num_points);
  return r;
}

Result ObjectSizeEstimator::run(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& input) const
{
  const Cloud& cloud = *input;
  const Params& params = params_;
  Result r;
  const bool organised = cloud.height > 1 && size_t(cloud.width) * cloud.height == cloud.size();
  std::vector<int> valid;
  if (!steps::cropToWorkspace(cloud, params, valid, r))
    return r;
  steps::Voxels vox;
  steps::voxelise(cloud, valid, params.voxel_leaf, vox);
  Cloud::Ptr centroids(new Cloud);
  centroids->swap(vox.centroids);
  std::vector<int> plane_inliers;
  if (!steps::findTable(cloud, centroids, params, r, plane_inliers))
    return r;
  const steps::TableFrame table(r.plane, *centroids, plane_inliers, params);
  for (int i : valid)
    if (std::abs(table.height(cloud[i].getVector3fMap())) <= params.plane_distance)
      r.table_indices.push_back(i);
  Cloud::Ptr cand(new Cloud);
  std::vector<int> cand_voxel;
  std::vector<std::vector<int>> clusters;
  if (!steps::objectClusters(centroids, table, params, r, cand, cand_voxel, clusters))
    return r;
  const size_t best = steps::pickCluster(clusters, *cand, params);
  // The raw points of the cluster's voxels that are themselves in the band (voxels straddle the min_height line).
  std::vector<char> in_cluster(centroids->size(), 0);
  for (int i : clusters[best])
    in_cluster[cand_voxel[i]] = 1;
  std::vector<int> object;
  for (size_t k = 0; k < valid.size(); ++k)
    if (in_cluster[vox.voxel_of[k]])
      object.push_back(valid[k]);
  object = table.candidates(input, object);
  const Eigen::Vector4f plane = r.plane;
  if (!steps::measurePoints(cloud, object, plane, params, r, r.object_indices))
    return r;
  if (organised && params.edge_pixels > 0.f && !r.object_indices.empty())
    steps::correctOutline(cloud, plane, params, r);
  steps::flagCutOff(cloud, organised, params, r);
  return r;
}
}  // namespace object_size
