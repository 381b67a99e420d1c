/**
 * @file benchmark.cpp
 * @brief Time ObjectSizeEstimator::estimate() per cloud: the real 640x480 PCD scenes, synthetic 640x576 organised
 *        clouds (Azure Kinect NFOV unbinned) and a scaling table over cloud sizes; with --voxels, our voxel grid
 *        (steps::voxelise) against pcl::VoxelGrid on the same points. Run it on one core:
 *        taskset -c 0 object_size_benchmark [--data DIR] [--runs N] [--voxels]
 */
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>

#include "object_size/estimator.h"
#include "object_size/steps.h"

#ifndef OBJECT_SIZE_DATA_DIR
#define OBJECT_SIZE_DATA_DIR "../shared/data"
#endif

using object_size::ObjectSizeEstimator;
using object_size::Params;
using object_size::Result;
namespace syn = object_size::synthetic;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace
{
struct Timing
{
  double median = 0.0, p90 = 0.0;
  Result last;
};

/// Wall times (ms, ascending) of @p runs calls of @p f after one warm-up call (page faults, allocator).
template <typename F>
std::vector<double> timesMs(int runs, F&& f)
{
  std::vector<double> ms;
  f();
  for (int i = 0; i < runs; ++i)
  {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms;
}

Timing timeIt(const ObjectSizeEstimator& est, const Cloud::ConstPtr& cloud, int runs)
{
  Timing t;
  const std::vector<double> ms = timesMs(runs, [&] { t.last = est.estimate(cloud); });
  t.median = ms[ms.size() / 2];
  t.p90 = ms[std::min(ms.size() - 1, size_t(std::ceil(0.9 * ms.size())) - 1)];
  return t;
}

/// A box and a lying cylinder on a table, seen from 0.75 m at 55 deg, rendered at width x height (same field of
/// view at every size).
Cloud::Ptr syntheticScene(int width, int height, Params& params, uint32_t seed)
{
  syn::Scene scene;
  scene.table_pose.linear() = Eigen::AngleAxisf(0.05f, Eigen::Vector3f::UnitX()).toRotationMatrix();
  syn::Box box;
  box.pose =
      scene.table_pose * Eigen::Translation3f(0.05f, 0.02f, 0.025f) * Eigen::AngleAxisf(0.5f, Eigen::Vector3f::UnitZ());
  scene.boxes.push_back(box);
  syn::Cylinder cyl;
  cyl.pose = scene.table_pose * Eigen::Translation3f(-0.15f, -0.05f, 0.03f) *
             Eigen::AngleAxisf(1.57f, Eigen::Vector3f::UnitY());
  scene.cylinders.push_back(cyl);
  syn::Camera cam;
  const float scale = float(width) / 640.f;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = 504.f * scale;
  cam.cx = 0.5f * width;
  cam.cy = 0.5f * height;
  cam.pose = syn::lookAt(Eigen::Vector3f(0.2f, -0.45f, 0.65f), Eigen::Vector3f::Zero());
  params.up = cam.pose.linear().transpose() * Eigen::Vector3f::UnitZ();
  return syn::render(scene, cam, 0.002f, 0.01f, seed);
}

size_t finitePoints(const Cloud& c)
{
  return std::count_if(c.begin(), c.end(), [](const pcl::PointXYZ& p) { return std::isfinite(p.z); });
}
std::vector<std::string> realFiles(const std::string& data)
{
  std::vector<std::string> files;
  for (int id : { 0, 10, 31, 43, 47 })
    files.push_back(data + "/tabletop/mosd/test" + std::to_string(id) + ".pcd");
  files.push_back(data + "/tabletop/pcl/table_scene_mug_stereo_textured.pcd");
  files.push_back(data + "/tabletop/pcl/milk_cartoon_all_small_clorox.pcd");
  return files;
}

/// The real clouds (mOSD and PCL scenes) under the datasets' up direction; their median times.
std::vector<double> realClouds(const std::string& data, int runs)
{
  // The datasets are optical frames of cameras looking ~45 deg down (see evaluate_mosd).
  Params real;
  real.up = Eigen::Vector3f(0.f, -1.f, -1.f);
  const std::vector<std::string> files = realFiles(data);
  std::vector<double> medians;
  for (const auto& f : files)
  {
    Cloud::Ptr cloud(new Cloud);
    if (pcl::io::loadPCDFile(f, *cloud) < 0)
    {
      std::printf("%-40s cannot read, skipped\n", f.c_str());
      continue;
    }
    const Timing t = timeIt(ObjectSizeEstimator(real), cloud, runs);
    medians.push_back(t.median);
    std::printf("%-40s %8zu %8zu %8.1f %8.1f  %s\n", f.substr(f.rfind('/') + 1).c_str(), cloud->size(),
                finitePoints(*cloud), t.median, t.p90, object_size::toString(t.last.status));
  }
  return medians;
}

/// Synthetic Azure Kinect NFOV unbinned clouds, three noise seeds; their median times.
std::vector<double> kinectClouds(int runs)
{
  std::vector<double> medians;
  for (uint32_t seed = 1; seed <= 3; ++seed)
  {
    Params p;
    const Cloud::Ptr cloud = syntheticScene(640, 576, p, seed);
    const Timing t = timeIt(ObjectSizeEstimator(p), cloud, runs);
    medians.push_back(t.median);
    std::printf("%-40s %8zu %8zu %8.1f %8.1f  %s (L %.1f mm)\n",
                ("synthetic 640x576 seed " + std::to_string(seed)).c_str(), cloud->size(), finitePoints(*cloud),
                t.median, t.p90, object_size::toString(t.last.status), 1e3 * t.last.length);
  }
  return medians;
}

/// The synthetic scene at four resolutions, also with a coarser voxel and without the smoothing.
void scaling(int runs)
{
  std::printf("\nScaling (synthetic scene, same field of view):\n");
  std::printf("%-12s %8s %8s %8s %8s %12s %12s\n", "size", "points", "finite", "median", "p90", "voxel 0.01",
              "no smoothing");
  const std::vector<std::pair<int, int>> sizes = { { 320, 250 }, { 452, 354 }, { 640, 576 }, { 1280, 800 } };
  for (const auto& [w, h] : sizes)
  {
    Params p;
    const Cloud::Ptr cloud = syntheticScene(w, h, p, 1);
    const Timing t = timeIt(ObjectSizeEstimator(p), cloud, runs);
    Params coarse = p;
    coarse.voxel_leaf = 0.01f;
    const Timing tc = timeIt(ObjectSizeEstimator(coarse), cloud, std::max(1, runs / 2));
    Params raw = p;
    raw.smooth_neighbours = 0;
    const Timing tr = timeIt(ObjectSizeEstimator(raw), cloud, std::max(1, runs / 2));
    std::printf("%4dx%-7d %8zu %8zu %8.1f %8.1f %12.1f %12.1f\n", w, h, cloud->size(), finitePoints(*cloud), t.median,
                t.p90, tc.median, tr.median);
  }
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

/// One cloud's finite points through steps::voxelise (centroids and each point's voxel) and pcl::VoxelGrid
/// (centroids only: the voxel of each point it gives only with a leaf layout over the whole bounding box).
void compareVoxels(const std::string& name, const Cloud::Ptr& cloud, float leaf, int runs)
{
  Result r;
  std::vector<int> valid;
  if (!object_size::steps::cropToWorkspace(*cloud, Params(), valid, r))
    return;
  object_size::steps::Voxels ours;
  const double ours_ms = median(timesMs(runs, [&] { object_size::steps::voxelise(*cloud, valid, leaf, ours); }));
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setIndices(pcl::IndicesPtr(new std::vector<int>(valid)));
  grid.setLeafSize(leaf, leaf, leaf);
  Cloud theirs;
  const double pcl_ms = median(timesMs(runs, [&] { grid.filter(theirs); }));
  std::printf("%-40s %6.3f %8zu %10.1f %10zu %10.1f %10zu\n", name.c_str(), leaf, valid.size(), ours_ms,
              ours.centroids.size(), pcl_ms, theirs.size());
}

/// Our voxel grid against pcl::VoxelGrid at the default 5 mm leaf, and at 1 mm (the smallest voxel_leaf allowed).
void voxels(const std::string& data, int runs)
{
  std::printf("\nVoxel grid: steps::voxelise (centroids + each point's voxel) vs pcl::VoxelGrid (centroids only)\n");
  std::printf("%-40s %6s %8s %10s %10s %10s %10s\n", "cloud", "leaf", "points", "ours ms", "voxels", "pcl ms",
              "voxels");
  for (const auto& f : realFiles(data))
  {
    Cloud::Ptr cloud(new Cloud);
    if (pcl::io::loadPCDFile(f, *cloud) < 0)
      continue;
    for (float leaf : { 0.005f, 0.001f })
      compareVoxels(f.substr(f.rfind('/') + 1), cloud, leaf, runs);
  }
  Params p;
  const Cloud::Ptr cloud = syntheticScene(640, 576, p, 1);
  for (float leaf : { 0.005f, 0.001f })
    compareVoxels("synthetic 640x576 seed 1", cloud, leaf, runs);
  std::printf(
      "(pcl::VoxelGrid returns the cloud unchanged, with a warning, when the voxels of the bounding box "
      "overflow an int)\n");
}
}  // namespace

int main(int argc, char** argv)
{
  std::string data = OBJECT_SIZE_DATA_DIR;
  int runs = 20;
  bool voxel_table = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc)
      data = argv[++i];
    else if (a == "--runs" && i + 1 < argc)
      runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--voxels")
      voxel_table = true;
    else
    {
      std::fprintf(stderr, "usage: %s [--data DIR] [--runs N] [--voxels]\n", argv[0]);
      return 2;
    }
  }
  if (voxel_table)
  {
    voxels(data, runs);
    return 0;
  }
  std::printf("estimate() wall time, %d runs per cloud (run under taskset -c 0 for one core)\n\n", runs);
  std::printf("%-40s %8s %8s %8s %8s  %s\n", "cloud", "points", "finite", "median", "p90", "status");
  const std::vector<double> real_medians = realClouds(data, runs);
  const std::vector<double> kinect_medians = kinectClouds(runs);
  scaling(runs);
  std::printf("\nmedian over real clouds %.1f ms; over synthetic 640x576 %.1f ms (target <= 100 ms on one core)\n",
              median(real_medians), median(kinect_medians));
  return 0;
}
