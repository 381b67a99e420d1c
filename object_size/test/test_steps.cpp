/**
 * @file test_steps.cpp
 * @brief Each step of the estimator (steps.h) on points built by hand, with the answer known: the crop, the voxel
 *        grid, the table among floor and walls, its outline, the clusters and the target, the outlier filter, the
 *        smoothing, the axis, the extents, the outline correction and the cut-off flag.
 */
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "object_size/steps.h"

namespace steps = object_size::steps;
using object_size::Method;
using object_size::Params;
using object_size::Result;
using object_size::Status;
using steps::Cloud;

namespace
{
pcl::PointXYZ point(float x, float y, float z)
{
  pcl::PointXYZ p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

/// A horizontal patch of points at height z, spacing step, appended to cloud.
void addPatch(Cloud& cloud, float x0, float x1, float y0, float y1, float z, float step)
{
  for (float x = x0; x <= x1 + 1e-6f; x += step)
    for (float y = y0; y <= y1 + 1e-6f; y += step)
      cloud.push_back(point(x, y, z));
}

/// A vertical patch (a wall) in the plane x = x_wall.
void addWall(Cloud& cloud, float x_wall, float y0, float y1, float z0, float z1, float step)
{
  for (float y = y0; y <= y1 + 1e-6f; y += step)
    for (float z = z0; z <= z1 + 1e-6f; z += step)
      cloud.push_back(point(x_wall, y, z));
}

/// A solid block of points (an object), spacing step.
void addBlock(Cloud& cloud, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float step)
{
  for (float x = lo.x(); x <= hi.x() + 1e-6f; x += step)
    for (float y = lo.y(); y <= hi.y() + 1e-6f; y += step)
      for (float z = lo.z(); z <= hi.z() + 1e-6f; z += step)
        cloud.push_back(point(x, y, z));
}

/// An organised cols x rows image of a horizontal patch at height z, pixels step apart.
Cloud organisedPatch(int cols, int rows, float step, float z)
{
  Cloud cloud;
  for (int row = 0; row < rows; ++row)
    for (int col = 0; col < cols; ++col)
      cloud.push_back(point(step * col, step * row, z));
  cloud.width = static_cast<uint32_t>(cols);
  cloud.height = static_cast<uint32_t>(rows);
  return cloud;
}

std::vector<int> allIndices(const Cloud& cloud)
{
  std::vector<int> all(cloud.size());
  for (size_t i = 0; i < all.size(); ++i)
    all[i] = static_cast<int>(i);
  return all;
}

/// Settings for clouds built in a z-up frame with no voxels.
Params zUp()
{
  Params p;
  p.up = Eigen::Vector3f::UnitZ();
  p.voxel_leaf = 0.f;
  return p;
}

const Eigen::Vector4f kFloor(0.f, 0.f, 1.f, 0.f);  // z = 0, normal up
}  // namespace

TEST(Crop, KeepsFinitePointsInsideTheBox)
{
  Cloud cloud;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  cloud.push_back(point(0.1f, 0.f, 0.f));    // 0: in
  cloud.push_back(point(nan, 0.f, 0.f));     // 1: NaN
  cloud.push_back(point(0.f, inf, 0.f));     // 2: inf
  cloud.push_back(point(0.f, 0.f, 2000.f));  // 3: beyond kMaxCoordinate
  cloud.push_back(point(2.f, 0.f, 0.f));     // 4: outside the box
  cloud.push_back(point(-0.9f, 0.9f, 0.f));  // 5: in
  Params p;
  p.workspace_min = Eigen::Vector3f(-1.f, -1.f, -1.f);
  p.workspace_max = Eigen::Vector3f(1.f, 1.f, 1.f);
  std::vector<int> valid;
  Result r;
  ASSERT_TRUE(steps::cropToWorkspace(cloud, p, valid, r));
  EXPECT_EQ(valid, (std::vector<int>{ 0, 5 }));
}

TEST(Crop, SaysWhetherThePointsAreInvalidOrOutside)
{
  Cloud nans;
  nans.push_back(point(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f));
  std::vector<int> valid;
  Result r;
  EXPECT_FALSE(steps::cropToWorkspace(nans, Params(), valid, r));
  EXPECT_EQ(r.status, Status::kNoValidPoints);
  EXPECT_NE(r.message.find("NaN or infinite"), std::string::npos) << r.message;

  Cloud outside;
  outside.push_back(point(5.f, 0.f, 0.f));
  Params p;
  p.workspace_max = Eigen::Vector3f(1.f, 1.f, 1.f);
  valid.clear();
  Result r2;
  EXPECT_FALSE(steps::cropToWorkspace(outside, p, valid, r2));
  EXPECT_NE(r2.message.find("workspace box"), std::string::npos) << r2.message;
}

TEST(Voxelise, CentroidsAndEachPointsVoxel)
{
  Cloud cloud;
  cloud.push_back(point(0.001f, 0.001f, 0.001f));  // voxel (0, 0, 0)
  cloud.push_back(point(0.012f, 0.001f, 0.001f));  // voxel (1, 0, 0)
  cloud.push_back(point(0.003f, 0.003f, 0.003f));  // voxel (0, 0, 0)
  cloud.push_back(point(-0.001f, 0.f, 0.f));       // voxel (-1, 0, 0): the grid is anchored at the origin
  steps::Voxels v;
  steps::voxelise(cloud, allIndices(cloud), 0.01f, v);
  ASSERT_EQ(v.centroids.size(), 3u);
  EXPECT_EQ(v.voxel_of, (std::vector<int>{ 0, 1, 0, 2 }));  // in order of first appearance
  EXPECT_NEAR(v.centroids[0].x, 0.002f, 1e-6f);
  EXPECT_NEAR(v.centroids[0].y, 0.002f, 1e-6f);
  EXPECT_NEAR(v.centroids[1].x, 0.012f, 1e-6f);
  EXPECT_NEAR(v.centroids[2].x, -0.001f, 1e-6f);

  // A subset falls into the same voxels as in the whole cloud.
  steps::Voxels sub;
  steps::voxelise(cloud, { 2, 3 }, 0.01f, sub);
  ASSERT_EQ(sub.centroids.size(), 2u);
  EXPECT_NEAR(sub.centroids[0].x, 0.003f, 1e-6f);
  EXPECT_NEAR(sub.centroids[1].x, -0.001f, 1e-6f);

  // Leaf 0: the points themselves.
  steps::Voxels raw;
  steps::voxelise(cloud, { 3, 1 }, 0.f, raw);
  ASSERT_EQ(raw.centroids.size(), 2u);
  EXPECT_EQ(raw.voxel_of, (std::vector<int>{ 0, 1 }));
  EXPECT_FLOAT_EQ(raw.centroids[1].x, 0.012f);
}

TEST(FindTable, TheHigherPlaneAboveTheFloorIsTheTable)
{
  Cloud::Ptr cloud(new Cloud);
  addPatch(*cloud, -1.f, 1.f, -1.f, 1.f, 0.f, 0.02f);       // floor, 10201 points
  addPatch(*cloud, -0.4f, 0.4f, -0.3f, 0.3f, 0.7f, 0.02f);  // table, 1271 points (12% of the floor)
  Params p = zUp();
  p.higher_plane_ratio = 0.1f;
  Result r;
  std::vector<int> inliers;
  ASSERT_TRUE(steps::findTable(*cloud, cloud, p, r, inliers)) << r.message;
  EXPECT_NEAR(r.plane[2], 1.f, 1e-4f);
  EXPECT_NEAR(r.plane[3], -0.7f, 1e-4f);
  EXPECT_EQ(inliers.size(), 41u * 31u);
  EXPECT_EQ(r.plane_inliers, inliers.size());

  // With the ratio above the table's share, the floor stays the table.
  p.higher_plane_ratio = 0.2f;
  Result floor;
  inliers.clear();
  ASSERT_TRUE(steps::findTable(*cloud, cloud, p, floor, inliers));
  EXPECT_NEAR(floor.plane[3], 0.f, 1e-4f);
}

TEST(FindTable, AWallIsSkippedAndAWallAloneIsNamed)
{
  Cloud::Ptr cloud(new Cloud);
  addWall(*cloud, 0.5f, -1.f, 1.f, 0.f, 1.f, 0.02f);        // 5151 points, 90 deg from up
  addPatch(*cloud, -0.4f, 0.4f, -0.3f, 0.3f, 0.2f, 0.02f);  // 1271 points
  Params p = zUp();
  p.min_plane_fraction = 0.f;
  Result r;
  std::vector<int> inliers;
  ASSERT_TRUE(steps::findTable(*cloud, cloud, p, r, inliers)) << r.message;
  EXPECT_NEAR(r.plane[3], -0.2f, 1e-4f);
  EXPECT_NEAR(r.plane_tilt, 0.f, 1e-3f);

  Cloud::Ptr wall(new Cloud);
  addWall(*wall, 0.5f, -1.f, 1.f, 0.f, 1.f, 0.02f);
  Result w;
  inliers.clear();
  EXPECT_FALSE(steps::findTable(*wall, wall, p, w, inliers));
  EXPECT_EQ(w.status, Status::kPlaneNotHorizontal);
  EXPECT_NE(w.message.find("90.0 deg from up"), std::string::npos) << w.message;
}

TEST(FindTable, TooFewInliersIsNoPlane)
{
  Cloud::Ptr cloud(new Cloud);
  addPatch(*cloud, 0.f, 0.1f, 0.f, 0.1f, 0.f, 0.01f);  // 121 points
  Params p = zUp();
  p.min_plane_points = 300;
  Result r;
  std::vector<int> inliers;
  EXPECT_FALSE(steps::findTable(*cloud, cloud, p, r, inliers));
  EXPECT_EQ(r.status, Status::kNoPlane);
  EXPECT_NE(r.message.find("no plane with 300 inliers"), std::string::npos) << r.message;
}

TEST(TableFrame, OutlineIsTheHullGrownByTheMargin)
{
  Cloud table;
  addPatch(table, -0.5f, 0.5f, -0.4f, 0.4f, 0.f, 0.05f);
  Params p = zUp();
  p.table_margin = 0.02f;
  const steps::TableFrame frame(kFloor, table, allIndices(table), p);
  ASSERT_TRUE(frame.outline());
  float max_x = 0.f, max_y = 0.f;
  for (const auto& v : *frame.outline())
  {
    max_x = std::max(max_x, std::abs(v.x));
    max_y = std::max(max_y, std::abs(v.y));
    EXPECT_NEAR(v.z, 0.f, 1e-6f);
  }
  // The corners move out along both edges' normals (a mitred offset).
  EXPECT_NEAR(max_x, 0.52f, 1e-4f);
  EXPECT_NEAR(max_y, 0.42f, 1e-4f);
}

TEST(TableFrame, CandidatesAreInTheBandAndOverTheTable)
{
  Cloud table;
  addPatch(table, -0.5f, 0.5f, -0.4f, 0.4f, 0.f, 0.05f);
  Params p = zUp();
  p.table_margin = 0.02f;
  p.min_height = 0.01f;
  p.max_height = 0.5f;
  Cloud::Ptr cloud(new Cloud);
  cloud->push_back(point(0.f, 0.f, 0.1f));     // 0: over the middle
  cloud->push_back(point(0.51f, 0.f, 0.1f));   // 1: over the margin
  cloud->push_back(point(0.53f, 0.f, 0.1f));   // 2: beyond it
  cloud->push_back(point(0.f, 0.f, 0.005f));   // 3: below min_height (the table's own noise)
  cloud->push_back(point(0.f, 0.f, 0.6f));     // 4: above max_height
  cloud->push_back(point(0.f, -0.41f, 0.3f));  // 5: over the margin on the other side
  const steps::TableFrame frame(kFloor, table, allIndices(table), p);
  EXPECT_EQ(frame.candidates(cloud, allIndices(*cloud)), (std::vector<int>{ 0, 1, 5 }));
  EXPECT_EQ(frame.candidates(cloud, { 2, 5 }), (std::vector<int>{ 5 }));
  EXPECT_NEAR(frame.height(Eigen::Vector3f(0.f, 0.f, 0.25f)), 0.25f, 1e-6f);

  p.within_table = false;
  const steps::TableFrame no_outline(kFloor, table, allIndices(table), p);
  EXPECT_FALSE(no_outline.outline());
  EXPECT_EQ(no_outline.candidates(cloud, allIndices(*cloud)), (std::vector<int>{ 0, 1, 2, 5 }));
}

TEST(Clusters, SizesOutsideTheLimitsAreCountedNotKept)
{
  Cloud::Ptr cloud(new Cloud);
  addBlock(*cloud, Eigen::Vector3f(0.f, 0.f, 0.f), Eigen::Vector3f(0.04f, 0.04f, 0.01f), 0.01f);  // 50 points
  addBlock(*cloud, Eigen::Vector3f(1.f, 0.f, 0.f), Eigen::Vector3f(1.01f, 0.04f, 0.f), 0.01f);    // 10 points
  addBlock(*cloud, Eigen::Vector3f(2.f, 0.f, 0.f), Eigen::Vector3f(2.09f, 0.09f, 0.04f), 0.01f);  // 500 points
  addBlock(*cloud, Eigen::Vector3f(3.f, 0.f, 0.f), Eigen::Vector3f(3.09f, 0.09f, 0.01f), 0.01f);  // 200 points
  const steps::Clusters c = steps::euclideanClusters(cloud, 0.015f, 30, 400);
  ASSERT_EQ(c.clusters.size(), 2u);
  EXPECT_EQ(c.clusters[0].size(), 200u);  // largest first
  EXPECT_EQ(c.clusters[1].size(), 50u);
  EXPECT_EQ(c.too_small, 1);
  EXPECT_EQ(c.too_large, 1);
  EXPECT_EQ(c.largest_rejected, 500);
  EXPECT_TRUE(steps::euclideanClusters(Cloud::Ptr(new Cloud), 0.015f, 1, 10).clusters.empty());
}

TEST(ObjectClusters, ClustersReachingMaxHeightAreBackground)
{
  Cloud table;
  addPatch(table, -0.5f, 0.5f, -0.5f, 0.5f, 0.f, 0.05f);
  Params p = zUp();
  p.max_height = 0.3f;
  p.min_cluster_size = 10;
  const steps::TableFrame frame(kFloor, table, allIndices(table), p);
  Cloud::Ptr centroids(new Cloud(table));
  addBlock(*centroids, Eigen::Vector3f(0.f, 0.f, 0.02f), Eigen::Vector3f(0.1f, 0.04f, 0.06f), 0.01f);     // object
  addBlock(*centroids, Eigen::Vector3f(-0.3f, 0.f, 0.02f), Eigen::Vector3f(-0.28f, 0.02f, 0.3f), 0.01f);  // post
  Result r;
  Cloud::Ptr cand(new Cloud);
  std::vector<int> cand_voxel;
  std::vector<std::vector<int>> clusters;
  ASSERT_TRUE(steps::objectClusters(centroids, frame, p, r, cand, cand_voxel, clusters)) << r.message;
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].size(), 11u * 5u * 5u);
  EXPECT_EQ(r.num_clusters, 1u);
  for (int i : clusters[0])
    EXPECT_GE((*centroids)[cand_voxel[i]].x, 0.f);

  // Only the post: NO_OBJECT, saying it reaches max_height.
  Cloud::Ptr post(new Cloud(table));
  addBlock(*post, Eigen::Vector3f(-0.3f, 0.f, 0.02f), Eigen::Vector3f(-0.28f, 0.02f, 0.3f), 0.01f);
  Result none;
  Cloud::Ptr cand2(new Cloud);
  cand_voxel.clear();
  clusters.clear();
  EXPECT_FALSE(steps::objectClusters(post, frame, p, none, cand2, cand_voxel, clusters));
  EXPECT_EQ(none.status, Status::kNoObject);
  EXPECT_NE(none.message.find("reach max_height"), std::string::npos) << none.message;
}

TEST(PickCluster, LargestOrNearestTheTarget)
{
  Cloud cloud;
  addBlock(cloud, Eigen::Vector3f(0.f, 0.f, 0.f), Eigen::Vector3f(0.02f, 0.02f, 0.f), 0.01f);  // 0..8: small
  addBlock(cloud, Eigen::Vector3f(1.f, 0.f, 0.f), Eigen::Vector3f(1.04f, 0.04f, 0.f), 0.01f);  // 9..33: large
  std::vector<std::vector<int>> clusters(2);
  for (int i = 0; i < 9; ++i)
    clusters[0].push_back(i);
  for (int i = 9; i < int(cloud.size()); ++i)
    clusters[1].push_back(i);
  Params p;
  EXPECT_EQ(steps::pickCluster(clusters, cloud, p), 1u);
  p.use_target_point = true;
  p.target_point = Eigen::Vector3f(0.1f, 0.f, 0.f);
  EXPECT_EQ(steps::pickCluster(clusters, cloud, p), 0u);
  p.target_point = Eigen::Vector3f(0.9f, 0.f, 0.f);
  EXPECT_EQ(steps::pickCluster(clusters, cloud, p), 1u);
}

TEST(StatisticalInliers, FarPointsAreOutliers)
{
  Cloud::Ptr cloud(new Cloud);
  addPatch(*cloud, 0.f, 0.2f, 0.f, 0.2f, 0.f, 0.01f);  // 441 points
  const size_t grid = cloud->size();
  cloud->push_back(point(0.1f, 0.1f, 0.3f));
  cloud->push_back(point(0.5f, 0.5f, 0.f));
  const std::vector<char> keep = steps::statisticalInliers(cloud, 20, 2.f);
  ASSERT_EQ(keep.size(), cloud->size());
  EXPECT_EQ(std::count(keep.begin(), keep.begin() + grid, 1), long(grid));
  EXPECT_EQ(keep[grid], 0);
  EXPECT_EQ(keep[grid + 1], 0);

  // Fewer points than k + 1: k is capped; a single point is kept.
  Cloud::Ptr few(new Cloud);
  few->push_back(point(0.f, 0.f, 0.f));
  EXPECT_EQ(steps::statisticalInliers(few, 20, 2.f), std::vector<char>(1, 1));
  few->push_back(point(0.01f, 0.f, 0.f));
  few->push_back(point(0.f, 0.01f, 0.f));
  EXPECT_EQ(steps::statisticalInliers(few, 20, 2.f), std::vector<char>(3, 1));
}

TEST(Smoothing, MovesPointsOntoTheirLocalPlane)
{
  std::mt19937 rng(4);
  std::normal_distribution<float> noise(0.f, 0.002f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      pts.emplace_back(0.005f * i, 0.005f * j, noise(rng));
  auto rms = [](const std::vector<Eigen::Vector3f>& v)
  {
    double s = 0.0;
    for (const auto& p : v)
      s += double(p.z()) * p.z();
    return std::sqrt(s / double(v.size()));
  };
  const double before = rms(pts);
  std::vector<Eigen::Vector3f> smoothed = pts;
  steps::smoothOntoLocalPlanes(smoothed, 16);
  EXPECT_LT(rms(smoothed), 0.5 * before);
  // Along the surface the points keep their place (within the noise).
  for (size_t i = 0; i < pts.size(); ++i)
    EXPECT_LT((smoothed[i] - pts[i]).head<2>().norm(), 0.004f);
  std::vector<Eigen::Vector3f> few(pts.begin(), pts.begin() + 3);
  const std::vector<Eigen::Vector3f> copy = few;
  steps::smoothOntoLocalPlanes(few, 16);
  EXPECT_EQ(few, copy);
}

TEST(PrincipalAxis, FollowsTheLongSide)
{
  const float angle = 0.5f;
  const Eigen::Vector2f dir(std::cos(angle), std::sin(angle)), across(-std::sin(angle), std::cos(angle));
  std::vector<Eigen::Vector2f> q;
  for (int i = -50; i <= 50; ++i)
    for (int j = -5; j <= 5; ++j)
      q.push_back(Eigen::Vector2f(1.f, 2.f) + 0.002f * i * dir + 0.002f * j * across);
  Eigen::Vector2f mean, e1;
  steps::principalAxis(q, mean, e1);
  EXPECT_NEAR(std::abs(e1.dot(dir)), 1.f, 1e-5f);
  EXPECT_NEAR(mean.x(), 1.f, 1e-5f);
  EXPECT_NEAR(mean.y(), 2.f, 1e-5f);
}

TEST(Extent, PercentilesAndExtrapolatedEnds)
{
  std::vector<float> v;
  for (int i = 0; i <= 100; ++i)
    v.push_back(float(i));
  EXPECT_FLOAT_EQ(steps::percentile(v, 0.5f), 50.f);
  EXPECT_FLOAT_EQ(steps::percentile(v, 0.255f), 25.5f);
  EXPECT_FLOAT_EQ(steps::percentile(v, 1.f), 100.f);
  std::vector<float> empty;
  EXPECT_EQ(steps::percentile(empty, 0.5f), 0.f);

  Params p;
  float lo = 0.f, hi = 0.f;
  p.extent_span = 0.f;
  steps::extent(v, p, lo, hi);
  EXPECT_FLOAT_EQ(lo, 1.f);
  EXPECT_FLOAT_EQ(hi, 99.f);
  // A uniform spread: the ends are extrapolated to the full extent.
  p.extent_span = 0.04f;
  steps::extent(v, p, lo, hi);
  EXPECT_NEAR(lo, 0.f, 1e-4f);
  EXPECT_NEAR(hi, 100.f, 1e-4f);
}

TEST(Footprint, ExtentAndPaperMethods)
{
  // A uniform 0.2 x 0.05 m rectangle centred at (0.01, -0.02) of the frame (c, e1, e2).
  std::vector<Eigen::Vector2f> q;
  for (int i = 0; i <= 200; ++i)
    for (int j = 0; j <= 50; ++j)
      q.emplace_back(-0.09f + 0.001f * i, -0.045f + 0.001f * j);
  const Eigen::Vector2f c(0.f, 0.f), e1(1.f, 0.f), e2(0.f, 1.f);
  Params p;
  float length, width, cs, ct;
  steps::footprint(q, c, e1, e2, p, length, width, cs, ct);
  // Extrapolated ends of 1 mm samples reach about half a sample beyond the outermost ones.
  EXPECT_NEAR(length, 0.2f, 1.5e-3f);
  EXPECT_NEAR(width, 0.05f, 1.5e-3f);
  EXPECT_NEAR(cs, 0.01f, 5e-4f);
  EXPECT_NEAR(ct, -0.02f, 5e-4f);
  // The paper's 2 x 95th percentile of the distance to the centroid: 5 % short, centred on c.
  p.method = Method::kPaper;
  const Eigen::Vector2f centroid(0.01f, -0.02f);
  steps::footprint(q, centroid, e1, e2, p, length, width, cs, ct);
  EXPECT_NEAR(length, 0.19f, 5e-4f);
  EXPECT_NEAR(width, 0.0475f, 1e-3f);
  EXPECT_EQ(cs, 0.f);
}

TEST(MeasurePoints, ABlockOnTheFloor)
{
  Cloud block;
  addBlock(block, Eigen::Vector3f(0.1f, 0.2f, 0.f), Eigen::Vector3f(0.3f, 0.24f, 0.05f), 0.002f);
  Params p = zUp();
  p.voxel_leaf = 0.005f;
  p.extent_span = 0.f;
  p.extent_low = 0.f;
  p.extent_high = 1.f;
  p.height_percentile = 1.f;
  p.smooth_neighbours = 0;  // the corners of a solid block are no surface (Smoothing tests it on one)
  Result r;
  std::vector<int> kept;
  ASSERT_TRUE(steps::measurePoints(block, allIndices(block), kFloor, p, r, kept)) << r.message;
  EXPECT_NEAR(r.length, 0.2f, 1e-3f);
  EXPECT_NEAR(r.width, 0.04f, 1e-3f);
  EXPECT_NEAR(r.height, 0.05f, 1e-3f);
  EXPECT_NEAR(r.position.x(), 0.2f, 1e-3f);
  EXPECT_NEAR(r.position.y(), 0.22f, 1e-3f);
  EXPECT_NEAR(r.position.z(), 0.025f, 1e-3f);
  EXPECT_NEAR(std::abs(r.axes.col(0).x()), 1.f, 1e-4f);
  EXPECT_NEAR(r.axes.col(2).z(), 1.f, 1e-6f);
  // The bottom layer (z = 0) is not above min_height: not measured.
  EXPECT_LT(kept.size(), block.size());
  EXPECT_EQ(r.num_points, kept.size());

  Cloud two;
  two.push_back(point(0.f, 0.f, 0.1f));
  two.push_back(point(0.1f, 0.f, 0.1f));
  Result none;
  EXPECT_FALSE(steps::measurePoints(two, allIndices(two), kFloor, p, none, kept));
  EXPECT_EQ(none.status, Status::kNoObject);
}

TEST(CorrectOutline, AddsTheLostPixelsFootprints)
{
  // An organised 20 x 10 image of a flat top, pixels 2 mm apart, all of them the object.
  const Cloud cloud = organisedPatch(20, 10, 0.002f, 0.05f);
  Params p;
  p.edge_pixels = 1.5f;
  Result r;
  r.object_indices = allIndices(cloud);
  r.length = 0.1f;
  r.width = 0.03f;
  steps::correctOutline(cloud, kFloor, p, r);
  EXPECT_NEAR(r.pixel_footprint, 0.002f, 1e-6f);
  EXPECT_NEAR(r.edge_correction, 0.006f, 1e-6f);
  EXPECT_NEAR(r.length, 0.106f, 1e-6f);
  EXPECT_NEAR(r.width, 0.036f, 1e-6f);

  // Steps that climb (a face tilted 45 deg or more) are not footprints: no correction from them.
  Result side;
  Cloud wall = cloud;
  for (auto& pt : wall)
    pt.z = pt.x + pt.y;
  side.object_indices = allIndices(wall);
  side.length = 0.1f;
  steps::correctOutline(wall, kFloor, p, side);
  EXPECT_EQ(side.edge_correction, 0.f);
  EXPECT_EQ(side.length, 0.1f);
}

TEST(FlagCutOff, WorkspaceFaceAndImageBorder)
{
  const Cloud cloud = organisedPatch(10, 10, 0.01f, 0.5f);
  Params p;
  p.image_border = 2;
  Result inside;
  inside.object_indices = { 44, 45, 54 };
  steps::flagCutOff(cloud, true, p, inside);
  EXPECT_EQ(inside.status, Status::kOk);
  EXPECT_EQ(inside.message.rfind("OK: ", 0), 0u) << inside.message;

  Result border;
  border.object_indices = { 44, 91 };  // row 9
  steps::flagCutOff(cloud, true, p, border);
  EXPECT_EQ(border.status, Status::kObjectAtEdge);
  EXPECT_TRUE(border.at_image_border);
  EXPECT_FALSE(border.at_workspace_edge);
  // Unorganised: no image border.
  Result loose;
  loose.object_indices = { 44, 91 };
  steps::flagCutOff(cloud, false, p, loose);
  EXPECT_EQ(loose.status, Status::kOk);

  p.workspace_max = Eigen::Vector3f(1.f, 1.f, 0.505f);
  Result face;
  face.object_indices = { 44 };
  steps::flagCutOff(cloud, true, p, face);
  EXPECT_TRUE(face.at_workspace_edge);
  EXPECT_NE(face.message.find("workspace box"), std::string::npos) << face.message;
}
