/**
 * @file test_estimator.cpp
 * @brief Known answers for ObjectSizeEstimator on ray-cast scenes (only the surfaces a camera sees, 2 mm depth noise
 *        along the rays, outliers), and every bad input.
 */
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "object_size/estimator.h"

using object_size::Method;
using object_size::ObjectSizeEstimator;
using object_size::Params;
using object_size::Result;
using object_size::Status;
namespace syn = object_size::synthetic;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace
{
constexpr float kDeg = float(M_PI / 180.0);

Eigen::Isometry3f rotXYZ(float rx, float ry, float rz, const Eigen::Vector3f& t = Eigen::Vector3f::Zero())
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = (Eigen::AngleAxisf(rz, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(ry, Eigen::Vector3f::UnitY()) *
                   Eigen::AngleAxisf(rx, Eigen::Vector3f::UnitX()))
                      .toRotationMatrix();
  pose.translation() = t;
  return pose;
}

/// A table tilted by 6 and 4 deg, seen obliquely from 0.8 m by a 640x576 camera.
struct TabletopScene
{
  syn::Scene scene;
  syn::Camera camera;
  Params params;

  TabletopScene()
  {
    scene.table_pose = rotXYZ(6.f * kDeg, -4.f * kDeg, 0.f);
    camera.pose = syn::lookAt(Eigen::Vector3f(0.2f, -0.45f, 0.7f), Eigen::Vector3f(0.f, 0.f, 0.f));
    // The table's up in the camera frame, as a calibrated setup would give it.
    params.up = camera.pose.linear().transpose() * Eigen::Vector3f::UnitZ();
    // The renderer keeps every pixel up to the outline: no invalidated edge pixels to make up for.
    params.edge_pixels = 0.f;
  }
  /// An overhead camera 75 deg above the table's far edge.
  void steepCamera()
  {
    camera.pose = syn::lookAt(Eigen::Vector3f(0.05f, -0.2f, 0.75f), Eigen::Vector3f(0.f, 0.f, 0.f));
    params.up = camera.pose.linear().transpose() * Eigen::Vector3f::UnitZ();
  }
  /// A pose on the table top: (x, y) on it, raised by z, turned by yaw about its normal.
  Eigen::Isometry3f onTable(float x, float y, float z, float yaw) const
  {
    return scene.table_pose * rotXYZ(0.f, 0.f, yaw, Eigen::Vector3f(x, y, z));
  }
  Eigen::Vector3f toCamera(const Eigen::Vector3f& world) const { return camera.pose.inverse() * world; }
  Eigen::Vector3f dirToCamera(const Eigen::Vector3f& world) const { return camera.pose.linear().transpose() * world; }
  Eigen::Vector3f tableNormal() const { return dirToCamera(scene.table_pose.linear().col(2)); }
  Cloud::Ptr render(float noise = 0.002f, float outliers = 0.01f, uint32_t seed = 3) const
  {
    return syn::render(scene, camera, noise, outliers, seed);
  }
};

float axisErrorDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b)
{
  return std::acos(std::min(1.f, std::abs(a.normalized().dot(b.normalized())))) / kDeg;
}

void expectPlane(const Result& r, const TabletopScene& s)
{
  ASSERT_TRUE(r.has_plane);
  EXPECT_LT(axisErrorDeg(r.plane.head<3>(), s.tableNormal()), 0.5f);
  EXPECT_GT(r.plane.head<3>().dot(s.tableNormal()), 0.f) << "normal must point up";
  // The camera is above the table: its origin is on the positive side.
  EXPECT_GT(r.plane[3], 0.f);
  EXPECT_NEAR(r.plane.head<3>().norm(), 1.f, 1e-4f);
}
}  // namespace

TEST(ObjectSizeEstimator, BoxOnTiltedTableKnownAnswer)
{
  TabletopScene s;
  syn::Box box;
  box.size = Eigen::Vector3f(0.20f, 0.06f, 0.05f);
  box.pose = s.onTable(0.04f, 0.03f, 0.025f, 32.f * kDeg);
  s.scene.boxes.push_back(box);
  ObjectSizeEstimator est(s.params);
  const Result r = est.estimate(s.render());
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  expectPlane(r, s);
  EXPECT_NEAR(r.length, 0.20f, 0.003f);
  EXPECT_NEAR(r.width, 0.06f, 0.003f);
  EXPECT_NEAR(r.height, 0.05f, 0.003f);
  EXPECT_LT((r.position - s.toCamera(box.pose.translation())).norm(), 0.003f);
  EXPECT_LT(axisErrorDeg(r.axes.col(0), s.dirToCamera(box.pose.linear().col(0))), 2.f);
  EXPECT_GT(r.num_points, 1000u);
  EXPECT_EQ(r.object_indices.size(), r.num_points);
  EXPECT_GT(r.table_indices.size(), 100000u);
}

// Issue 12 audit: the estimator keeps nothing of the caller's cloud (no shared pointer, no search tree on it); the
// cloud may be freed as soon as estimate() returns, and the result stays whole (run under ASan by make sanitize).
TEST(ObjectSizeEstimator, KeepsNoReferenceToTheCloud)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.0f, 0.0f, 0.025f, 10.f * kDeg);
  s.scene.boxes.push_back(box);
  const ObjectSizeEstimator est(s.params);
  Cloud::Ptr cloud = s.render();
  const Result r = est.estimate(cloud);
  EXPECT_EQ(cloud.use_count(), 1);
  cloud.reset();
  const Result again = est.estimate(s.render());
  ASSERT_TRUE(r.hasObject()) << r.message;
  EXPECT_EQ(r.length, again.length);
  EXPECT_EQ(r.object_indices, again.object_indices);
  EXPECT_EQ(r.table_indices.size(), again.table_indices.size());
}

// A depth camera drops the pixels on both sides of a depth jump; the estimator gives them back (edge_pixels = 1).
TEST(ObjectSizeEstimator, InvalidatedOutlinePixelsAreMadeUpFor)
{
  TabletopScene s;
  s.steepCamera();
  syn::Box box;
  box.size = Eigen::Vector3f(0.20f, 0.06f, 0.05f);
  box.pose = s.onTable(0.f, 0.f, 0.025f, 20.f * kDeg);
  s.scene.boxes.push_back(box);
  Cloud::Ptr cloud = s.render(0.001f, 0.f);
  // Invalidate both pixels of every 4-neighbour pair whose ranges differ by more than 1 cm, as the sensor does.
  const int w = int(cloud->width), h = int(cloud->height);
  std::vector<char> drop(cloud->size(), 0);
  const auto range = [&](int i) { return cloud->points[i].getVector3fMap().norm(); };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
    {
      const int i = v * w + u;
      for (const int j : { u + 1 < w ? i + 1 : -1, v + 1 < h ? i + w : -1 })
      {
        if (j < 0)
          continue;
        const float a = range(i), b = range(j);
        if (std::isfinite(a) && std::isfinite(b) && std::abs(a - b) > 0.01f)
          drop[i] = drop[j] = 1;
      }
    }
  for (size_t i = 0; i < cloud->size(); ++i)
    if (drop[i])
      cloud->points[i].x = cloud->points[i].y = cloud->points[i].z = std::numeric_limits<float>::quiet_NaN();

  Params p = s.params;
  p.edge_pixels = 1.f;
  const Result r = ObjectSizeEstimator(p).estimate(cloud);
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_GT(r.pixel_footprint, 0.0005f);
  EXPECT_NEAR(r.edge_correction, 2.f * r.pixel_footprint, 1e-6f);
  EXPECT_NEAR(r.length, 0.20f, 0.003f);
  EXPECT_NEAR(r.width, 0.06f, 0.003f);
  p.edge_pixels = 0.f;
  const Result uncorrected = ObjectSizeEstimator(p).estimate(cloud);
  ASSERT_EQ(uncorrected.status, Status::kOk) << uncorrected.message;
  EXPECT_LT(uncorrected.length, r.length - 0.001f) << "the outline pixels are lost without the correction";
}

TEST(ObjectSizeEstimator, PoseAxesAreRightHandedWithDocumentedSign)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.f, 0.f, 0.025f, -70.f * kDeg);
  s.scene.boxes.push_back(box);
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_GE(r.axes.col(0).x(), 0.f);
  EXPECT_NEAR(r.axes.determinant(), 1.f, 1e-4f);
  EXPECT_LT((r.axes.col(2) - r.plane.head<3>()).norm(), 1e-5f);
  EXPECT_LT((r.orientation.toRotationMatrix() - r.axes).norm(), 1e-4f);
  // The same cloud twice gives the same answer (RANSAC is seeded).
  const Result again = ObjectSizeEstimator(s.params).estimate(s.render());
  EXPECT_EQ(again.length, r.length);
  EXPECT_EQ(again.position, r.position);
}

TEST(ObjectSizeEstimator, CylinderLyingDown)
{
  // From 75 deg above the table: seen from 55 deg, the far flank below the tangent ray is hidden and the width
  // comes out r (1 - cos 35 deg) = 5 mm short, which no estimator can see.
  TabletopScene s;
  s.steepCamera();
  syn::Cylinder cyl;
  cyl.radius = 0.03f;
  cyl.length = 0.16f;
  // Axis along the table's local x turned by 20 deg: a lying cylinder's axis is its local z.
  cyl.pose = s.onTable(-0.02f, 0.02f, 0.03f, 20.f * kDeg) * rotXYZ(0.f, 90.f * kDeg, 0.f);
  s.scene.cylinders.push_back(cyl);
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_NEAR(r.length, 0.16f, 0.003f);
  // Across a round profile the points thin out towards the silhouette (and the last mm is hidden): 5 mm.
  EXPECT_NEAR(r.width, 0.06f, 0.005f);
  EXPECT_NEAR(r.height, 0.06f, 0.003f);
  EXPECT_LT((r.position - s.toCamera(cyl.pose.translation())).norm(), 0.003f);
  EXPECT_LT(axisErrorDeg(r.axes.col(0), s.dirToCamera(cyl.pose.linear().col(2))), 2.f);
}

TEST(ObjectSizeEstimator, CylinderStanding)
{
  TabletopScene s;
  s.steepCamera();
  syn::Cylinder cyl;
  cyl.radius = 0.035f;
  cyl.length = 0.12f;
  cyl.pose = s.onTable(0.03f, -0.02f, 0.06f, 0.f);
  s.scene.cylinders.push_back(cyl);
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  // A disc has no principal axis; only the sizes and the centre are defined.
  // A disc's projection thins out towards its rim, so the percentiles cut more than on a box: 5 mm.
  EXPECT_NEAR(r.length, 0.07f, 0.005f);
  EXPECT_NEAR(r.width, 0.07f, 0.005f);
  EXPECT_NEAR(r.height, 0.12f, 0.003f);
  EXPECT_LT((r.position - s.toCamera(cyl.pose.translation())).norm(), 0.003f);
}

TEST(ObjectSizeEstimator, TargetPointChoosesEachOfTwoObjects)
{
  TabletopScene s;
  syn::Box box;
  box.size = Eigen::Vector3f(0.12f, 0.05f, 0.04f);
  box.pose = s.onTable(-0.12f, 0.f, 0.02f, 10.f * kDeg);
  syn::Box big;
  big.size = Eigen::Vector3f(0.22f, 0.08f, 0.06f);
  big.pose = s.onTable(0.12f, 0.05f, 0.03f, -40.f * kDeg);
  s.scene.boxes = { box, big };
  const Cloud::Ptr cloud = s.render();

  Result r = ObjectSizeEstimator(s.params).estimate(cloud);
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_EQ(r.num_clusters, 2u);
  EXPECT_NEAR(r.length, 0.22f, 0.003f) << "without a target point: the largest";

  for (const auto& b : { box, big })
  {
    Params p = s.params;
    p.use_target_point = true;
    // A point a few cm off the box's top, as a rough configured position would be.
    p.target_point = s.toCamera(b.pose * Eigen::Vector3f(0.03f, 0.01f, 0.05f));
    r = ObjectSizeEstimator(p).estimate(cloud);
    ASSERT_EQ(r.status, Status::kOk) << r.message;
    EXPECT_NEAR(r.length, b.size.x(), 0.003f);
    EXPECT_NEAR(r.width, b.size.y(), 0.003f);
    EXPECT_LT((r.position - s.toCamera(b.pose.translation())).norm(), 0.003f);
  }
}

TEST(ObjectSizeEstimator, PaperMethodUnderestimatesUniformBarByFivePercent)
{
  // Straight from above: the bar's top face, a uniform strip, is nearly all that is seen.
  TabletopScene s;
  s.scene.table_pose = Eigen::Isometry3f::Identity();
  s.camera.pose = syn::lookAt(Eigen::Vector3f(0.f, 0.f, 0.7f), Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitY());
  s.params.up = s.dirToCamera(Eigen::Vector3f::UnitZ());
  syn::Box bar;
  bar.size = Eigen::Vector3f(0.30f, 0.04f, 0.02f);
  bar.pose = s.onTable(0.f, 0.f, 0.01f, 15.f * kDeg);
  s.scene.boxes.push_back(bar);
  const Cloud::Ptr cloud = s.render(0.001f, 0.f);

  Params paper = s.params;
  paper.method = Method::kPaper;
  const Result rp = ObjectSizeEstimator(paper).estimate(cloud);
  const Result re = ObjectSizeEstimator(s.params).estimate(cloud);
  ASSERT_EQ(rp.status, Status::kOk) << rp.message;
  ASSERT_EQ(re.status, Status::kOk) << re.message;
  EXPECT_NEAR(rp.length / 0.30f, 0.95f, 0.01f);
  EXPECT_NEAR(re.length, 0.30f, 0.003f);
}

TEST(ObjectSizeEstimator, OrganisedCloudWithNaNs)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.f, 0.05f, 0.025f, 75.f * kDeg);
  s.scene.boxes.push_back(box);
  Cloud::Ptr cloud = s.render();
  // A third of the pixels dropped, as on shiny or dark surfaces.
  std::mt19937 rng(5);
  for (auto& p : *cloud)
    if (rng() % 3 == 0)
      p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  const Result r = ObjectSizeEstimator(s.params).estimate(cloud);
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_NEAR(r.length, 0.20f, 0.003f);
  EXPECT_NEAR(r.width, 0.06f, 0.003f);
  EXPECT_LT((r.position - s.toCamera(box.pose.translation())).norm(), 0.003f);
  for (int i : r.object_indices)
    ASSERT_TRUE(std::isfinite((*cloud)[i].x));
}

TEST(ObjectSizeEstimator, UnorganisedColouredCloud)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.f, 0.f, 0.025f, 0.f);
  s.scene.boxes.push_back(box);
  const Cloud::Ptr xyz = s.render();
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr rgb(new pcl::PointCloud<pcl::PointXYZRGB>);
  for (const auto& p : *xyz)
    if (std::isfinite(p.x))
    {
      pcl::PointXYZRGB q;
      q.x = p.x;
      q.y = p.y;
      q.z = p.z;
      rgb->push_back(q);
    }
  const Result r = ObjectSizeEstimator(s.params).estimate(rgb);
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_NEAR(r.length, 0.20f, 0.003f);
}

TEST(ObjectSizeEstimator, AutoUpOrientsNormalTowardsSensor)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.f, 0.f, 0.025f, 0.f);
  s.scene.boxes.push_back(box);
  Params p;
  p.auto_up = true;
  const Result r = ObjectSizeEstimator(p).estimate(s.render());
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  expectPlane(r, s);
  EXPECT_NEAR(r.height, 0.05f, 0.003f);
}

TEST(ObjectSizeEstimator, MeasureOnKnownPointsMatchesEstimate)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.f, 0.f, 0.025f, 50.f * kDeg);
  s.scene.boxes.push_back(box);
  const Cloud::Ptr cloud = s.render();
  // The filter would thin already filtered points once more.
  s.params.outlier_filter = false;
  ObjectSizeEstimator est(s.params);
  const Result r = est.estimate(cloud);
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  Cloud object;
  for (int i : r.object_indices)
    object.push_back((*cloud)[i]);
  const Result m = est.measure(object, r.plane);
  ASSERT_EQ(m.status, Status::kOk) << m.message;
  EXPECT_NEAR(m.length, r.length, 1e-4f);
  EXPECT_LT((m.position - r.position).norm(), 1e-4f);
}

TEST(ObjectSizeEstimatorBadInput, EmptyCloud)
{
  ObjectSizeEstimator est;
  EXPECT_EQ(est.estimate(Cloud::ConstPtr()).status, Status::kEmptyCloud);
  const Result r = est.estimate(Cloud::ConstPtr(new Cloud));
  EXPECT_EQ(r.status, Status::kEmptyCloud);
  EXPECT_FALSE(r.message.empty());
  EXPECT_FALSE(r.hasObject());
}

TEST(ObjectSizeEstimatorBadInput, AllNaN)
{
  Cloud::Ptr cloud(new Cloud(640, 480));
  for (auto& p : *cloud)
    p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  const Result r = ObjectSizeEstimator().estimate(cloud);
  EXPECT_EQ(r.status, Status::kNoValidPoints) << r.message;
}

TEST(ObjectSizeEstimatorBadInput, InfiniteAndHugeCoordinates)
{
  TabletopScene s;
  s.scene.boxes.push_back(syn::Box());
  s.scene.boxes.back().pose = s.onTable(0.f, 0.f, 0.025f, 0.f);
  Cloud::Ptr cloud = s.render();
  (*cloud)[0].x = std::numeric_limits<float>::infinity();
  (*cloud)[1].z = 1e30f;
  (*cloud)[2].y = -std::numeric_limits<float>::max();
  const Result r = ObjectSizeEstimator(s.params).estimate(cloud);
  EXPECT_EQ(r.status, Status::kOk) << r.message;
}

TEST(ObjectSizeEstimatorBadInput, NothingInsideWorkspace)
{
  TabletopScene s;
  Params p = s.params;
  p.workspace_min = Eigen::Vector3f(5.f, 5.f, 5.f);
  p.workspace_max = Eigen::Vector3f(6.f, 6.f, 6.f);
  const Result r = ObjectSizeEstimator(p).estimate(s.render());
  EXPECT_EQ(r.status, Status::kNoValidPoints) << r.message;
}

TEST(ObjectSizeEstimatorBadInput, RandomPointsHaveNoPlane)
{
  Cloud::Ptr cloud(new Cloud);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  for (int i = 0; i < 30000; ++i)
    cloud->push_back(pcl::PointXYZ(u(rng), u(rng), 1.f + u(rng)));
  const Result r = ObjectSizeEstimator().estimate(cloud);
  EXPECT_EQ(r.status, Status::kNoPlane) << r.message;
  EXPECT_FALSE(r.has_plane);
}

TEST(ObjectSizeEstimatorBadInput, OnlyAWall)
{
  // A camera looking level at a wall 1 m away; the configured up is world z.
  TabletopScene s;
  s.scene.table_pose = rotXYZ(0.f, -90.f * kDeg, 0.f, Eigen::Vector3f(1.f, 0.f, 0.5f));
  s.scene.table_size = Eigen::Vector2f(2.f, 2.f);
  s.camera.pose = syn::lookAt(Eigen::Vector3f(0.f, 0.f, 0.5f), Eigen::Vector3f(1.f, 0.f, 0.5f));
  s.params.up = s.dirToCamera(Eigen::Vector3f::UnitZ());
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  EXPECT_EQ(r.status, Status::kPlaneNotHorizontal) << r.message;
  EXPECT_FALSE(r.hasObject());
}

TEST(ObjectSizeEstimatorBadInput, WallBehindTableIsSkipped)
{
  // The wall holds more points than the table: the first RANSAC plane is the wall, the second the table.
  TabletopScene s;
  s.camera.pose = syn::lookAt(Eigen::Vector3f(-0.2f, 0.f, 0.6f), Eigen::Vector3f(0.4f, 0.f, 0.1f));
  s.params.up = s.dirToCamera(s.scene.table_pose.linear().col(2));
  syn::Box wall;
  wall.size = Eigen::Vector3f(0.02f, 3.f, 2.f);
  wall.pose = rotXYZ(0.f, 0.f, 0.f, Eigen::Vector3f(0.5f, 0.f, 0.9f));
  syn::Box box;
  box.pose = s.onTable(0.2f, 0.f, 0.025f, 80.f * kDeg);
  s.scene.boxes = { wall, box };
  // The wall's foot above the table is a cluster too (it does not reach max_height within the image); the
  // configured target point picks the box.
  s.params.use_target_point = true;
  s.params.target_point = s.toCamera(box.pose.translation());
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  expectPlane(r, s);
  EXPECT_NEAR(r.length, 0.20f, 0.003f);
}

TEST(ObjectSizeEstimatorBadInput, TableOnlyHasNoObject)
{
  TabletopScene s;
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  EXPECT_EQ(r.status, Status::kNoObject) << r.message;
  expectPlane(r, s);
  EXPECT_FALSE(r.table_indices.empty());
  EXPECT_TRUE(r.object_indices.empty());
}

TEST(ObjectSizeEstimatorBadInput, ObjectAtWorkspaceEdgeIsFlaggedButMeasured)
{
  TabletopScene s;
  syn::Box box;
  box.pose = s.onTable(0.f, 0.f, 0.025f, 0.f);
  s.scene.boxes.push_back(box);
  Params p = s.params;
  // Cut the box in half with the box's x face.
  p.workspace_max.x() = s.toCamera(box.pose.translation()).x();
  const Result r = ObjectSizeEstimator(p).estimate(s.render());
  EXPECT_EQ(r.status, Status::kObjectAtEdge) << r.message;
  EXPECT_TRUE(r.hasObject());
  EXPECT_TRUE(r.at_workspace_edge);
  EXPECT_GT(r.length, 0.02f);
}

TEST(ObjectSizeEstimatorBadInput, ObjectAtImageBorderIsFlagged)
{
  TabletopScene s;
  s.scene.table_size = Eigen::Vector2f(3.f, 3.f);
  syn::Box box;
  box.pose = s.onTable(0.f, 0.f, 0.025f, 0.f);
  s.scene.boxes.push_back(box);
  // Narrow field of view: the box fills and overflows the image.
  s.camera.fx = s.camera.fy = 2500.f;
  const Result r = ObjectSizeEstimator(s.params).estimate(s.render());
  ASSERT_TRUE(r.hasObject()) << r.message;
  EXPECT_EQ(r.status, Status::kObjectAtEdge) << r.message;
  EXPECT_TRUE(r.at_image_border);
}

TEST(ObjectSizeEstimatorBadInput, InvalidParamsThrowAndKeepOld)
{
  Params p;
  p.voxel_leaf = -1.f;
  EXPECT_FALSE(p.validate().empty());
  EXPECT_THROW(ObjectSizeEstimator{ p }, std::invalid_argument);
  ObjectSizeEstimator est;
  p = Params();
  p.min_height = 0.6f;
  EXPECT_NE(est.setParams(p).find("min_height"), std::string::npos);
  EXPECT_FLOAT_EQ(est.params().min_height, Params().min_height);
}

TEST(ObjectSizeEstimatorBadInput, MissingXyzFields)
{
  EXPECT_EQ(object_size::checkXyzFields({ "x", "y", "z", "rgb" }), "");
  EXPECT_EQ(object_size::checkXyzFields({ "x", "rgb" }), "missing field(s) y, z (has: x, rgb)");
  EXPECT_NE(object_size::checkXyzFields({}).find("none"), std::string::npos);
}

TEST(ObjectSizeEstimatorBadInput, MeasureWithDegeneratePlane)
{
  Cloud c;
  c.push_back(pcl::PointXYZ(0, 0, 0));
  EXPECT_EQ(ObjectSizeEstimator().measure(c, Eigen::Vector4f::Zero()).status, Status::kNoPlane);
  EXPECT_EQ(ObjectSizeEstimator().measure(c, Eigen::Vector4f(0, 0, 1, 0)).status, Status::kNoObject);
}
