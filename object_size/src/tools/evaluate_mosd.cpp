/**
 * @file evaluate_mosd.cpp
 * @brief Segmentation check on real Kinect scenes: for every labelled object of the mOSD test scenes, the estimate
 *        on the scene (other objects removed) against the same measurement on the object's labelled points with the
 *        plane of the table-labelled points; then the PCL mug and milk scenes.
 *
 * Usage: object_size_evaluate_mosd [--data DIR] [--json PATH] [--up auto|x,y,z (default 0,-1,-1)] [--tolerance M]
 */
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>

#include "object_size/estimator.h"

#ifndef OBJECT_SIZE_DATA_DIR
#define OBJECT_SIZE_DATA_DIR "../shared/data"
#endif

using object_size::ObjectSizeEstimator;
using object_size::Params;
using object_size::Result;
using object_size::Status;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace
{
struct Row
{
  std::string scene;
  int object = 0;
  int labelled_points = 0;
  Result est, ref;
  double iou = 0.0;
  double ms = 0.0;
};

double centreErr(const Result& a, const Result& b)
{
  return (a.position - b.position).norm();
}

std::string jsonResult(const Result& r)
{
  std::ostringstream o;
  o.precision(6);
  o << "{\"status\": \"" << object_size::toString(r.status) << "\", \"length\": " << r.length
    << ", \"width\": " << r.width << ", \"height\": " << r.height << ", \"position\": [" << r.position.x() << ", "
    << r.position.y() << ", " << r.position.z() << "], \"plane\": [" << r.plane[0] << ", " << r.plane[1] << ", "
    << r.plane[2] << ", " << r.plane[3] << "], \"num_points\": " << r.num_points << "}";
  return o.str();
}

bool parseUp(const std::string& s, Params& p)
{
  if (s == "auto")
  {
    p.auto_up = true;
    return true;
  }
  float x, y, z;
  if (std::sscanf(s.c_str(), "%f,%f,%f", &x, &y, &z) != 3)
    return false;
  p.auto_up = false;
  p.up = Eigen::Vector3f(x, y, z);
  return true;
}
/// One labelled object @p k of a scene: the estimate on the scene with the other objects blanked (the target point
/// its labelled centroid) against measure() on its labelled points and the plane of the table-labelled ones.
Row evaluateObject(const pcl::PointCloud<pcl::PointXYZRGBL>& scene, const Cloud::Ptr& table, int id, int k, int count,
                   const Params& params)
{
  Row row;
  row.scene = "test" + std::to_string(id);
  row.object = k;
  row.labelled_points = count;
  Cloud::Ptr cloud(new Cloud);
  cloud->resize(scene.size());
  cloud->width = scene.width;
  cloud->height = scene.height;
  cloud->is_dense = false;
  Cloud labelled;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  std::set<int> truth;
  int finite = 0;
  for (size_t i = 0; i < scene.size(); ++i)
  {
    const auto& p = scene[i];
    const int obj = p.label >= 10 ? int(p.label / 10) : 0;
    auto& q = (*cloud)[i];
    if (obj != 0 && obj != k)
    {
      q.x = q.y = q.z = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    if (obj == k && std::isfinite(p.x))
    {
      labelled.push_back(q);
      centroid += Eigen::Vector3d(p.x, p.y, p.z);
      truth.insert(int(i));
      ++finite;
    }
  }
  Params p = params;
  p.use_target_point = finite > 0;
  p.target_point = (centroid / std::max(1, finite)).cast<float>();
  ObjectSizeEstimator est(p);
  const auto t0 = std::chrono::steady_clock::now();
  row.est = est.estimate(cloud);
  row.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const Result table_fit = est.estimate(table);
  if (table_fit.has_plane)
  {
    row.ref = est.measure(labelled, table_fit.plane);
    // The labelled points lose the same outline pixels: the same correction (Params::edge_pixels) on both.
    row.ref.length += row.est.edge_correction;
    row.ref.width += row.est.edge_correction;
  }
  else
    row.ref = table_fit;
  int inter = 0;
  for (int i : row.est.object_indices)
    inter += truth.count(i);
  const int uni = int(truth.size() + row.est.object_indices.size()) - inter;
  row.iou = uni > 0 ? double(inter) / uni : 0.0;
  return row;
}

void printRow(const Row& row)
{
  const Result& e = row.est;
  const Result& r = row.ref;
  if (e.hasObject() && r.hasObject())
    std::printf(
        "%-7s %3d %6d | %7.1f %7.1f %7.1f | %7.1f %7.1f %7.1f | %+6.1f %+6.1f %+6.1f %6.1f | %5.2f %6.1f "
        "%s\n",
        row.scene.c_str(), row.object, row.labelled_points, 1e3 * e.length, 1e3 * e.width, 1e3 * e.height,
        1e3 * r.length, 1e3 * r.width, 1e3 * r.height, 1e3 * (e.length - r.length), 1e3 * (e.width - r.width),
        1e3 * (e.height - r.height), 1e3 * centreErr(e, r), row.iou, row.ms, object_size::toString(e.status));
  else
    std::printf("%-7s %3d %6d | %s / ref %s\n", row.scene.c_str(), row.object, row.labelled_points, e.message.c_str(),
                r.message.c_str());
}

/// Every labelled object of mOSD scene @p id (a missing file is said and skipped).
void evaluateScene(const std::string& data, int id, const Params& params, std::vector<Row>& rows)
{
  const std::string path = data + "/tabletop/mosd/test" + std::to_string(id) + ".pcd";
  pcl::PointCloud<pcl::PointXYZRGBL> scene;
  if (pcl::io::loadPCDFile(path, scene) < 0)
  {
    std::printf("test%-3d: cannot read %s, skipped\n", id, path.c_str());
    return;
  }
  std::map<int, int> object_count;
  std::set<uint32_t> labels;
  for (const auto& p : scene)
  {
    labels.insert(p.label);
    if (p.label >= 10)
      object_count[int(p.label / 10)]++;
  }
  // Plane of the table-labelled points, found by the same RANSAC (a table-only cloud gives NO_OBJECT + plane).
  Cloud::Ptr table(new Cloud);
  for (const auto& p : scene)
    if (p.label >= 1 && p.label <= 9)
      table->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  for (const auto& [k, count] : object_count)
  {
    rows.push_back(evaluateObject(scene, table, id, k, count, params));
    printRow(rows.back());
  }
  std::string lab;
  for (uint32_t l : labels)
    lab += " " + std::to_string(l);
  std::printf("        labels in %s:%s\n", path.c_str(), lab.c_str());
}

struct Summary
{
  int n = 0, ok_len = 0, ok_centre = 0, ok_both = 0;
};

/// How many objects came out within @p tol in length and centre; those outside, printed.
Summary summarise(const std::vector<Row>& rows, double tol)
{
  Summary s;
  std::vector<std::string> failures;
  for (const auto& row : rows)
  {
    ++s.n;
    const bool measured = row.est.hasObject() && row.ref.hasObject();
    const bool len = measured && std::abs(row.est.length - row.ref.length) <= tol;
    const bool cen = measured && centreErr(row.est, row.ref) <= tol;
    s.ok_len += len;
    s.ok_centre += cen;
    s.ok_both += len && cen;
    if (!(len && cen))
    {
      char buf[400];
      if (!measured)
        std::snprintf(buf, sizeof(buf), "%s obj %d: %s", row.scene.c_str(), row.object, row.est.message.c_str());
      else
        std::snprintf(buf, sizeof(buf), "%s obj %d: dL %+.1f mm, dC %.1f mm, IoU %.2f, %u vs %u points",
                      row.scene.c_str(), row.object, 1e3 * (row.est.length - row.ref.length),
                      1e3 * centreErr(row.est, row.ref), row.iou, row.est.num_points, row.ref.num_points);
      failures.push_back(buf);
    }
  }
  std::printf("\nSummary: %d objects; length within %.0f mm: %d, centre within %.0f mm: %d, both: %d\n", s.n, tol * 1e3,
              s.ok_len, tol * 1e3, s.ok_centre, s.ok_both);
  for (const auto& f : failures)
    std::printf("  outside: %s\n", f.c_str());
  return s;
}

/// The PCL scenes (no labels, reported against the README's figures): every cluster, largest first.
std::vector<std::pair<std::string, Result>> pclScenes(const std::string& data, const Params& params)
{
  std::printf("\nPCL scenes (largest cluster):\n");
  std::vector<std::pair<std::string, Result>> pcl_rows;
  for (const char* name : { "table_scene_mug_stereo_textured", "milk_cartoon_all_small_clorox" })
  {
    const std::string path = data + "/tabletop/pcl/" + name + ".pcd";
    pcl::PointCloud<pcl::PointXYZRGBA>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZRGBA>);
    if (pcl::io::loadPCDFile(path, *cloud) < 0)
    {
      std::printf("  %s: cannot read, skipped\n", path.c_str());
      continue;
    }
    ObjectSizeEstimator est(params);
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = est.estimate(pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr(cloud));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  %-34s %s\n    normal (%.3f %.3f %.3f), %.1f ms\n", name, r.message.c_str(), r.plane[0], r.plane[1],
                r.plane[2], ms);
    pcl_rows.emplace_back(name, r);
    // Every cluster, largest first: measure the largest, blank its points, repeat.
    Cloud::Ptr rest(new Cloud);
    pcl::copyPointCloud(*cloud, *rest);
    Result c = r;
    for (int i = 0; i < 8 && c.hasObject(); ++i)
    {
      std::printf("    cluster %d: L %6.1f W %6.1f H %6.1f mm, %5u points, centre (%+.3f %+.3f %+.3f) %s\n", i + 1,
                  1e3 * c.length, 1e3 * c.width, 1e3 * c.height, c.num_points, c.position.x(), c.position.y(),
                  c.position.z(), object_size::toString(c.status));
      pcl_rows.emplace_back(std::string(name) + "#" + std::to_string(i + 1), c);
      for (int j : c.object_indices)
        (*rest)[j].x = (*rest)[j].y = (*rest)[j].z = std::numeric_limits<float>::quiet_NaN();
      c = est.estimate(rest);
    }
  }
  std::printf("  (README: mug ~109 mm tall, ~129 x 84 mm with handle; milk carton model ~258 x 152 x 111 mm)\n");
  return pcl_rows;
}

void writeJson(const std::string& json_path, double tol, const std::vector<Row>& rows, const Summary& s,
               const std::vector<std::pair<std::string, Result>>& pcl_rows)
{
  std::ofstream out(json_path);
  out << "{\n  \"tolerance\": " << tol << ",\n  \"mosd\": [\n";
  for (size_t i = 0; i < rows.size(); ++i)
    out << "    {\"scene\": \"" << rows[i].scene << "\", \"object\": " << rows[i].object
        << ", \"labelled_points\": " << rows[i].labelled_points << ", \"iou\": " << rows[i].iou
        << ", \"ms\": " << rows[i].ms << ", \"estimate\": " << jsonResult(rows[i].est)
        << ", \"reference\": " << jsonResult(rows[i].ref) << "}" << (i + 1 < rows.size() ? "," : "") << "\n";
  out << "  ],\n  \"summary\": {\"objects\": " << s.n << ", \"length_ok\": " << s.ok_len
      << ", \"centre_ok\": " << s.ok_centre << ", \"both_ok\": " << s.ok_both << "},\n  \"pcl\": [\n";
  for (size_t i = 0; i < pcl_rows.size(); ++i)
    out << "    {\"scene\": \"" << pcl_rows[i].first << "\", \"estimate\": " << jsonResult(pcl_rows[i].second) << "}"
        << (i + 1 < pcl_rows.size() ? "," : "") << "\n";
  out << "  ]\n}\n";
  std::printf("JSON written to %s\n", json_path.c_str());
}
}  // namespace

int main(int argc, char** argv)
{
  // The datasets are optical frames (y down) of cameras looking ~45 deg down at the table.
  std::string data = OBJECT_SIZE_DATA_DIR, json_path, up = "0,-1,-1";
  double tol = 0.005;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc)
      data = argv[++i];
    else if (a == "--json" && i + 1 < argc)
      json_path = argv[++i];
    else if (a == "--up" && i + 1 < argc)
      up = argv[++i];
    else if (a == "--tolerance" && i + 1 < argc)
      tol = std::atof(argv[++i]);
    else
    {
      std::fprintf(stderr, "usage: %s [--data DIR] [--json PATH] [--up auto|x,y,z] [--tolerance M]\n", argv[0]);
      return 2;
    }
  }
  Params params;
  if (!parseUp(up, params))
  {
    std::fprintf(stderr, "--up: expected auto or x,y,z, got %s\n", up.c_str());
    return 2;
  }
  std::vector<Row> rows;
  std::printf(
      "mOSD: estimate on the scene (other objects removed, target = labelled centroid) vs measure() on the "
      "labelled points\n");
  std::printf("%-7s %3s %6s | %7s %7s %7s | %7s %7s %7s | %6s %6s %6s %6s | %5s %6s %s\n", "scene", "obj", "lab_n",
              "L mm", "W mm", "H mm", "refL", "refW", "refH", "dL", "dW", "dH", "dC", "IoU", "ms", "status");
  for (int id : { 0, 2, 4, 6, 8, 10, 12, 14, 31, 33, 35, 37, 39, 41, 43, 47 })
    evaluateScene(data, id, params, rows);
  const Summary summary = summarise(rows, tol);
  const auto pcl_rows = pclScenes(data, params);
  if (!json_path.empty())
    writeJson(json_path, tol, rows, summary, pcl_rows);
  return 0;
}
