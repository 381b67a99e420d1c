/**
 * @file steps.h
 * @brief The steps of ObjectSizeEstimator::estimate() (README "Library" 1 to 10) as functions of their own, each
 *        unit-tested on its own. estimate() chains them; most users want estimator.h only. A step that can stop the
 *        pipeline returns false and fills Result::status and Result::message with the reason.
 *
 * PCL does the generic work: RANSAC (sample_consensus), Euclidean clusters (segmentation), statistical outlier
 * removal (filters), the table outline (surface ConvexHull + segmentation ExtractPolygonalPrismData). The voxel grid
 * is ours: pcl::VoxelGrid cannot say which voxel each point went to without a dense leaf layout of the whole bounding
 * box, and is slower even without that map (`benchmark --voxels`).
 */
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "object_size/estimator.h"

namespace object_size
{
namespace steps
{
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

/// Coordinates beyond this (m) are invalid: no depth sensor measures a kilometre, and it keeps voxel keys in 21 bits
/// per axis for leaves down to 1 mm.
constexpr float kMaxCoordinate = 1000.f;

/// printf into a std::string (messages are one line, cut at 511 characters).
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

/// Step 1: the indices of the finite points inside the workspace box; false (NO_VALID_POINTS) when there are none.
bool cropToWorkspace(const Cloud& cloud, const Params& params, std::vector<int>& valid, Result& r);

/// Voxel centroids of a point subset, and which voxel each point went to.
struct Voxels
{
  Cloud centroids;
  std::vector<int> voxel_of;  ///< per entry of the input index list: its centroid
};

/// Step 2: the centroids of the voxels of edge @p leaf that the points @p indices fall in, in order of first
/// appearance; leaf 0: the points themselves. The grid is anchored at the origin, so a subset of the points falls
/// into the same voxels as in the whole cloud. One pass over the points (open-addressing hash on the voxel key).
void voxelise(const Cloud& cloud, const std::vector<int>& indices, float leaf, Voxels& out);

/// Step 3: the table, the largest RANSAC plane within max_tilt of up. Tilted planes (walls) are removed and RANSAC
/// rerun; a horizontal plane above it with at least higher_plane_ratio of its inliers is the table instead (the
/// floor). Fills r.plane (normal up), r.plane_tilt, r.plane_inliers; @p plane_inliers are indices of @p centroids.
/// @p cloud gives the sensor origin (auto_up). False (NO_PLANE, PLANE_NOT_HORIZONTAL) when there is no table.
bool findTable(const Cloud& cloud, const Cloud::Ptr& centroids, const Params& params, Result& r,
               std::vector<int>& plane_inliers);

/// Step 4: the table's plane and outline: what counts as an object candidate.
class TableFrame
{
public:
  /// @p plane normal up; @p plane_inliers index @p centroids. The outline (within_table) is the convex hull of the
  /// inliers projected on the plane, each edge moved out by table_margin.
  TableFrame(const Eigen::Vector4f& plane, const Cloud& centroids, const std::vector<int>& plane_inliers,
             const Params& params);

  /// m above the plane (negative below).
  float height(const Eigen::Vector3f& p) const { return normal_.dot(p) + offset_; }

  /// The entries of @p indices whose points lie more than min_height and at most max_height above the plane and, with
  /// an outline, over it (pcl::ExtractPolygonalPrismData).
  std::vector<int> candidates(const Cloud::ConstPtr& cloud, const std::vector<int>& indices) const;

  /// The grown outline, a convex polygon in the plane; null without one (within_table off, or fewer than 3
  /// vertices).
  const Cloud::ConstPtr& outline() const { return outline_; }

private:
  void grow(Cloud& polygon) const;

  Eigen::Vector3f normal_;
  float offset_;
  float min_height_, max_height_, margin_;
  Cloud::ConstPtr outline_;
};

/// Euclidean clusters (pcl::EuclideanClusterExtraction) of @p cloud between min_size and max_size points, largest
/// first; counts what was rejected, for the message.
struct Clusters
{
  std::vector<std::vector<int>> clusters;
  int too_small = 0, too_large = 0, largest_rejected = 0;
};
Clusters euclideanClusters(const Cloud::ConstPtr& cloud, float tolerance, int min_size, int max_size);

/// Step 5: the candidate voxels (@p candidates: centroid indices, @p candidate_cloud: their points) and their clusters
/// (indices of candidate_cloud), those reaching the top of the band dropped (a wall, a person, the arm: they go on
/// above it). Fills r.num_clusters; false (NO_OBJECT) when no cluster is left.
bool objectClusters(const Cloud::ConstPtr& centroids, const TableFrame& table, const Params& params, Result& r,
                    Cloud::Ptr& candidate_cloud, std::vector<int>& candidates, std::vector<std::vector<int>>& clusters);

/// Step 5b: the target cluster: the one with a point nearest target_point (use_target_point), else the largest.
size_t pickCluster(const std::vector<std::vector<int>>& clusters, const Cloud& cloud, const Params& params);

/// Statistical outlier removal (pcl::StatisticalOutlierRemoval, k capped at the points - 1): keep[i] is 1 when
/// point i's mean distance to its k nearest is within mean + stddev_mul x stddev of all of them.
std::vector<char> statisticalInliers(const Cloud::ConstPtr& cloud, int k, float stddev_mul);

/// Step 6: the points of @p indices in the height band above @p plane, the outliers among them dropped (judged on
/// voxel centroids: a regular density, and cheap): the points to measure (raw, or the centroids without
/// full_resolution) and in @p kept which entries of @p indices they come from.
std::vector<Eigen::Vector3f> bandPoints(const Cloud& cloud, const std::vector<int>& indices,
                                        const Eigen::Vector4f& plane, const Params& params, std::vector<int>& kept);

/// Step 6b: moves each point onto the plane fitted to its k nearest neighbours (k >= 4, else nothing): removes the
/// sensor noise across the surface (which biases every extreme outwards) and keeps the point's place along it.
void smoothOntoLocalPlanes(std::vector<Eigen::Vector3f>& pts, int k);

/// An orthonormal basis (u, v) of the plane with unit normal n, u x v = n.
void planeBasis(const Eigen::Vector3f& n, Eigen::Vector3f& u, Eigen::Vector3f& v);

/// Step 7: the principal axis @p e1 (unit) of the 2D points @p q and their @p mean.
void principalAxis(const std::vector<Eigen::Vector2f>& q, Eigen::Vector2f& mean, Eigen::Vector2f& e1);

/// Value at fraction f of the sorted values (linear between neighbours); values is reordered. 0 when empty.
float percentile(std::vector<float>& values, float f);

/// Ends of the extent of @p values between extent_low and extent_high. With extent_span, each end is continued to
/// 0 % (100 %) along the slope of the quantile function over the next extent_span: a uniform spread (a flat face
/// seen from above) then gives its full extent instead of 98 % of it, while a dense rim (a side face) barely moves.
void extent(std::vector<float>& values, const Params& params, float& lo, float& hi);

/// Step 8: length and width of @p q along and across @p e1 from @p c (kExtent or kPaper), and the footprint's
/// centre offsets (cs, ct) along e1 and e2.
void footprint(const std::vector<Eigen::Vector2f>& q, const Eigen::Vector2f& c, const Eigen::Vector2f& e1,
               const Eigen::Vector2f& e2, const Params& params, float& length, float& width, float& cs, float& ct);

/// Steps 6 to 8 and 10, shared by estimate() and measure(): band, outlier filter, smoothing, projection, axes,
/// extents, height, pose. Fills the measurement of @p r; @p kept: which entries of @p indices were measured. False
/// (NO_OBJECT) when fewer than 3 points remain.
bool measurePoints(const Cloud& cloud, const std::vector<int>& indices, const Eigen::Vector4f& plane,
                   const Params& params, Result& r, std::vector<int>& kept);

/// Step 9: depth cameras invalidate the pixels on both sides of a depth jump, so the object of an organised @p cloud
/// comes out edge_pixels short at each end of its length and width. Adds 2 x edge_pixels pixel footprints (the median
/// distance between adjacent r.object_indices pixels on faces facing up, with at least 10 such steps) to both.
void correctOutline(const Cloud& cloud, const Eigen::Vector4f& plane, const Params& params, Result& r);

/// Step 11: a cut-off object has a point of r.object_indices within edge_margin of a finite face of the workspace
/// box, or (organised) within image_border pixels of the border: OBJECT_AT_EDGE, else OK; the summary message.
void flagCutOff(const Cloud& cloud, bool organised, const Params& params, Result& r);
}  // namespace steps
}  // namespace object_size
