/**
 * @file estimator.h
 * @brief Object size from an RGB-D point cloud (METHOD.md section 7): table plane by RANSAC, the object cluster
 *        above it, and its length along the principal axis, width, height and centre pose. No ROS in here: a PCL
 *        cloud in, a plain Result out. The nodelet converts messages, transforms to the target frame and logs.
 */
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace object_size
{
/// Outcome of one estimate. kOk and kObjectAtEdge carry a measurement; the others do not.
enum class Status : uint8_t
{
  kOk = 0,
  kEmptyCloud,          ///< null cloud or zero points
  kNoValidPoints,       ///< every point is NaN/inf, or none lies inside the workspace box
  kNoPlane,             ///< RANSAC found no plane with enough inliers
  kPlaneNotHorizontal,  ///< planes were found, but each is tilted beyond max_tilt from `up` (a wall)
  kNoObject,            ///< table found, but no cluster between min_height and max_height above it
  kObjectAtEdge,        ///< measured, but the cluster touches the workspace box or the image border (may be cut)
  kInvalidParams,       ///< Params::validate() failed; message names the field
};

/// "OK", "EMPTY_CLOUD", "NO_VALID_POINTS", "NO_PLANE", "PLANE_NOT_HORIZONTAL", "NO_OBJECT", "OBJECT_AT_EDGE",
/// "INVALID_PARAMS".
const char* toString(Status status);

/// How length and width are read off the points projected on the principal and width axes.
enum class Method : uint8_t
{
  kExtent,  ///< between the low and high percentiles; centre = middle of that extent (geometric centre, default)
  kPaper,   ///< 2 x the 95th percentile of |offset from the centroid|; centre = centroid (underestimates ~5%)
};

/// Every setting of the pipeline. Lengths in metres in the cloud frame, angles in radians. Point counts marked
/// "downsampled" count voxel centroids (raw points when voxel_leaf is 0).
struct Params
{
  /// Workspace box in the cloud frame; points outside are ignored. Default: unbounded.
  Eigen::Vector3f workspace_min = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());
  Eigen::Vector3f workspace_max = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());

  /// Voxel edge for segmentation (plane, clusters, outlier filter); 0 = off, else in [0.001, 0.1].
  float voxel_leaf = 0.005f;

  float plane_distance = 0.01f;    ///< RANSAC inlier distance to the plane, (0, 0.1]
  int plane_max_iterations = 500;  ///< RANSAC iterations per plane (stops earlier at 99% confidence), >= 1
  int plane_attempts = 3;          ///< planes tried in turn: each tilted (wall) plane is removed and RANSAC rerun, >= 1
  int min_plane_points = 300;      ///< downsampled inliers a table needs (300 voxels of 5 mm = 0.0075 m^2), >= 3
  float min_plane_fraction = 0.1f;  ///< share of the downsampled points a table needs, [0, 1]; random clutter fails

  /// Up direction in the cloud frame: the table normal is oriented along it and may be tilted from it by at most
  /// max_tilt. Default -z: an optical frame (z forward, y down) looking down at the table.
  Eigen::Vector3f up = Eigen::Vector3f(0.f, 0.f, -1.f);
  float max_tilt = 0.7854f;  ///< rad (45 deg), (0, pi/2]; a wall is ~90 deg off
  /// true: ignore `up` and orient the normal towards the sensor origin (cloud->sensor_origin_); no tilt check, so
  /// a wall facing the camera is taken for a table.
  bool auto_up = false;
  /// A horizontal plane above the largest one (which is then the floor) is the table when it has at least this
  /// share of the largest plane's (downsampled) inliers, [0, 1]; 0 = always the largest. A box top is far smaller.
  float higher_plane_ratio = 0.2f;

  float min_height = 0.01f;    ///< object points lie more than this above the plane, [0, max_height)
  float max_height = 0.5f;     ///< ... and at most this above it
  bool within_table = true;    ///< keep only points whose projection lies inside the table inliers' convex hull
  float table_margin = 0.02f;  ///< m the hull is grown by (objects overhanging its rim, occluded rim), >= 0

  float cluster_tolerance = 0.02f;  ///< Euclidean cluster neighbour distance, (0, 1]
  int min_cluster_size = 30;        ///< downsampled points, >= 1; smaller clusters are not objects
  int max_cluster_size = 200000;    ///< downsampled points, >= min_cluster_size; larger clusters are background

  bool use_target_point = false;  ///< true: the cluster nearest target_point (any of its points); else the largest
  Eigen::Vector3f target_point = Eigen::Vector3f::Zero();  ///< cloud frame

  bool outlier_filter = true;   ///< statistical outlier removal on the cluster's (downsampled) points
  int outlier_neighbours = 20;  ///< k of the filter, >= 1
  float outlier_stddev = 2.0f;  ///< mean k-distance above mean + this x stddev is an outlier, > 0

  /// Each measured point is moved onto the plane of its k nearest neighbours before measuring (0 = off, <= 100):
  /// removes the noise across the surface, which otherwise pushes the height and every extent outwards by ~2 sigma.
  int smooth_neighbours = 16;

  /// true: measure with every raw point of the cluster's voxels (more points at the percentiles); false: with
  /// the voxel centroids.
  bool full_resolution = true;

  /// Organised clouds: pixels invalidated at each end of the object's outline (depth cameras, the Azure Kinect's
  /// and tactile_sim's included, drop the pixels on both sides of a depth jump); length and width get
  /// 2 x edge_pixels pixel footprints back. 0 = no correction (a cloud that keeps every pixel), at most 10.
  /// Unorganised clouds are never corrected.
  float edge_pixels = 1.0f;

  Method method = Method::kExtent;
  float extent_low = 0.01f;   ///< kExtent: low percentile as a fraction, [0, 0.5)
  float extent_high = 0.99f;  ///< kExtent: high percentile, (extent_low, 1]
  /// kExtent: each end is extrapolated to 0 / 100 % from the quantile slope over this span of fractions (1 % to 5 %),
  /// so a uniform face is not shortened by the 2 % the percentiles cut; 0 = plain percentiles, [0, 0.2].
  float extent_span = 0.04f;
  float paper_percentile = 0.95f;   ///< kPaper: percentile of |offset|, (0, 1]
  float height_percentile = 0.99f;  ///< percentile of the height above the plane read as the height, (0, 1]; 1 = max

  float edge_margin = 0.01f;  ///< a cluster point this close to a finite workspace face flags kObjectAtEdge, >= 0
  int image_border = 3;       ///< organised clouds: a cluster point this many pixels from the border flags it, >= 0

  /// Empty when usable, else a sentence naming the first bad field and its range.
  std::string validate() const;
};

/// What estimate() found. Fields below `plane` are filled when status is kOk or kObjectAtEdge (hasObject()).
struct Result
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  Status status = Status::kEmptyCloud;
  std::string message;  ///< says which step stopped and why, or a one-line summary

  bool has_plane = false;
  /// a, b, c, d of a x + b y + c z + d = 0 in the cloud frame, (a, b, c) unit and pointing up (towards the sensor).
  Eigen::Vector4f plane = Eigen::Vector4f::Zero();
  float plane_tilt = 0.f;          ///< rad between the normal and Params::up (0 with auto_up)
  uint32_t plane_inliers = 0;      ///< downsampled inliers of the chosen plane
  std::vector<int> table_indices;  ///< input points within plane_distance of the plane (inside the workspace)

  float length = 0.f;  ///< m along the principal axis
  float width = 0.f;   ///< m across it in the plane
  float height = 0.f;  ///< m of the top above the plane
  /// Geometric centre in the plane, raised by height / 2 along the normal (kPaper: the centroid instead).
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  /// Columns x, y, z: x along the principal axis, z the plane normal, y = z cross x. Sign of x: its component
  /// along the cloud frame's x is >= 0 (if that is within 1e-3 of 0: its y component is >= 0).
  Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();  ///< the same rotation as axes
  uint32_t num_points = 0;          ///< points measured (raw or downsampled, see full_resolution)
  std::vector<int> object_indices;  ///< input points measured (estimate() only; empty from measure())
  uint32_t num_clusters = 0;        ///< clusters between min_cluster_size and max_cluster_size
  bool at_workspace_edge = false;
  bool at_image_border = false;
  float pixel_footprint = 0.f;  ///< m between adjacent object pixels (organised clouds), 0 if not measured
  float edge_correction =
      0.f;  ///< m added to length and width for the pixels lost at the outline (Params::edge_pixels)

  bool hasObject() const { return status == Status::kOk || status == Status::kObjectAtEdge; }
};

/// Finds the table and measures the object on it. estimate() is const and keeps no state, so one estimator may
/// serve several threads. Nothing of an input cloud (no pointer, no view, no search tree on it) outlives the call:
/// the Result holds copies and indices only, and the caller may free the cloud as soon as estimate() returns.
class ObjectSizeEstimator
{
public:
  /// @throws std::invalid_argument with Params::validate()'s sentence when params are unusable.
  explicit ObjectSizeEstimator(const Params& params = Params());

  /// Replaces the settings; returns validate()'s sentence and keeps the old ones when they are unusable.
  std::string setParams(const Params& params);
  const Params& params() const { return params_; }

  /// The whole pipeline on one cloud, organised or not, NaNs allowed. Never throws for any cloud content; a null
  /// or empty cloud gives kEmptyCloud. Indices in the Result refer to this cloud.
  Result estimate(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud) const;
  /// Same on the xyz of a coloured cloud (copies the coordinates).
  Result estimate(const pcl::PointCloud<pcl::PointXYZRGB>::ConstPtr& cloud) const;
  Result estimate(const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud) const;

  /// Only the measuring steps (height band, outlier filter, projection, axes, extents) on points already known to
  /// be the object, with a known plane (normal up). For ground truth from labelled points; kNoObject when fewer
  /// than 3 points remain in the height band.
  Result measure(const pcl::PointCloud<pcl::PointXYZ>& object, const Eigen::Vector4f& plane) const;

private:
  Result run(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud) const;

  Params params_;
};

/// For the nodelet's PointCloud2 check: empty when x, y and z are all among field_names, else "missing field(s)
/// y, z (has: x, rgb)".
std::string checkXyzFields(const std::vector<std::string>& field_names);

/// Ray-cast synthetic scenes for tests and benchmarks (no noise model beyond depth noise and outliers).
namespace synthetic
{
/// Pinhole camera; the cloud comes out in its optical frame (x right, y down, z forward).
struct Camera
{
  int width = 640;
  int height = 576;
  float fx = 504.f, fy = 504.f, cx = 320.f, cy = 288.f;    ///< about the Azure Kinect NFOV unbinned
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  ///< camera optical frame in the world
  float max_range = 5.f;                                   ///< beyond it: NaN
};

/// A solid box; pose = its centre and axes in the world.
struct Box
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  Eigen::Vector3f size = Eigen::Vector3f(0.2f, 0.06f, 0.05f);
};

/// A solid cylinder with closed caps; its axis is the local z axis, centred at pose.
struct Cylinder
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  float radius = 0.03f;
  float length = 0.15f;
};

struct Scene
{
  bool has_table = true;
  Eigen::Isometry3f table_pose = Eigen::Isometry3f::Identity();  ///< table top at local z = 0, normal local +z
  Eigen::Vector2f table_size = Eigen::Vector2f(1.2f, 0.8f);      ///< along local x, y
  std::vector<Box, Eigen::aligned_allocator<Box>> boxes;
  std::vector<Cylinder, Eigen::aligned_allocator<Cylinder>> cylinders;
};

/// Organised cloud (camera.width x camera.height), NaN where a ray hits nothing within max_range. depth_noise:
/// stddev in m along each ray (how an RGB-D camera errs); outlier_fraction of the hits are moved to a uniform random
/// depth between 0.2 m and the hit. Deterministic for a seed.
pcl::PointCloud<pcl::PointXYZ>::Ptr render(const Scene& scene, const Camera& camera, float depth_noise = 0.f,
                                           float outlier_fraction = 0.f, uint32_t seed = 1);

/// Camera at `eye` looking at `target` with the image's up (-y) as close to world_up as possible.
Eigen::Isometry3f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target,
                         const Eigen::Vector3f& world_up = Eigen::Vector3f::UnitZ());
}  // namespace synthetic
}  // namespace object_size
