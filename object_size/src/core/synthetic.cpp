/**
 * @file synthetic.cpp
 * @brief Ray-cast tabletop scenes (a finite table, boxes, cylinders) for tests and benchmarks: only the surfaces a
 *        camera sees, organised like a depth camera's cloud.
 */
#include <cmath>
#include <limits>
#include <random>

#include "object_size/estimator.h"

namespace object_size
{
namespace synthetic
{
namespace
{
constexpr float kNoHit = std::numeric_limits<float>::infinity();
constexpr float kEps = 1e-9f;

float hitTable(const Scene& scene, const Eigen::Vector3f& o, const Eigen::Vector3f& d)
{
  const Eigen::Isometry3f inv = scene.table_pose.inverse();
  const Eigen::Vector3f ol = inv * o, dl = inv.linear() * d;
  if (std::abs(dl.z()) < kEps)
    return kNoHit;
  const float t = -ol.z() / dl.z();
  if (t <= 0.f)
    return kNoHit;
  const Eigen::Vector3f p = ol + t * dl;
  return std::abs(p.x()) <= 0.5f * scene.table_size.x() && std::abs(p.y()) <= 0.5f * scene.table_size.y() ? t : kNoHit;
}

float hitBox(const Box& box, const Eigen::Vector3f& o, const Eigen::Vector3f& d)
{
  const Eigen::Isometry3f inv = box.pose.inverse();
  const Eigen::Vector3f ol = inv * o, dl = inv.linear() * d;
  float t_min = -kNoHit, t_max = kNoHit;
  for (int a = 0; a < 3; ++a)
  {
    const float h = 0.5f * box.size[a];
    if (std::abs(dl[a]) < kEps)
    {
      if (std::abs(ol[a]) > h)
        return kNoHit;
      continue;
    }
    float t1 = (-h - ol[a]) / dl[a], t2 = (h - ol[a]) / dl[a];
    if (t1 > t2)
      std::swap(t1, t2);
    t_min = std::max(t_min, t1);
    t_max = std::min(t_max, t2);
  }
  return t_min <= t_max && t_min > 0.f ? t_min : kNoHit;
}

float hitCylinder(const Cylinder& cyl, const Eigen::Vector3f& o, const Eigen::Vector3f& d)
{
  const Eigen::Isometry3f inv = cyl.pose.inverse();
  const Eigen::Vector3f ol = inv * o, dl = inv.linear() * d;
  const float half = 0.5f * cyl.length, r2 = cyl.radius * cyl.radius;
  float best = kNoHit;
  const float a = dl.x() * dl.x() + dl.y() * dl.y();
  if (a > kEps)
  {
    const float b = 2.f * (ol.x() * dl.x() + ol.y() * dl.y());
    const float c = ol.x() * ol.x() + ol.y() * ol.y() - r2;
    const float disc = b * b - 4.f * a * c;
    if (disc >= 0.f)
    {
      const float sq = std::sqrt(disc);
      for (float t : { (-b - sq) / (2.f * a), (-b + sq) / (2.f * a) })
        if (t > 0.f && std::abs(ol.z() + t * dl.z()) <= half)
        {
          best = std::min(best, t);
          break;
        }
    }
  }
  if (std::abs(dl.z()) > kEps)
    for (float zc : { -half, half })
    {
      const float t = (zc - ol.z()) / dl.z();
      const Eigen::Vector3f p = ol + t * dl;
      if (t > 0.f && p.x() * p.x() + p.y() * p.y() <= r2)
        best = std::min(best, t);
    }
  return best;
}
}  // namespace

Eigen::Isometry3f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& world_up)
{
  const Eigen::Vector3f z = (target - eye).normalized();
  Eigen::Vector3f up = world_up - world_up.dot(z) * z;
  // Looking along world_up: any image up will do; take world y.
  if (up.norm() < 1e-6f)
    up = Eigen::Vector3f::UnitY() - Eigen::Vector3f::UnitY().dot(z) * z;
  const Eigen::Vector3f y = -up.normalized();
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear().col(0) = y.cross(z);
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr render(const Scene& scene, const Camera& camera, float depth_noise,
                                           float outlier_fraction, uint32_t seed)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->width = static_cast<uint32_t>(std::max(0, camera.width));
  cloud->height = static_cast<uint32_t>(std::max(0, camera.height));
  cloud->resize(size_t(cloud->width) * cloud->height);
  cloud->is_dense = false;
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 1.f);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  const Eigen::Vector3f o = camera.pose.translation();
  const Eigen::Matrix3f rotation = camera.pose.linear();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int row = 0; row < camera.height; ++row)
    for (int col = 0; col < camera.width; ++col)
    {
      const Eigen::Vector3f ray_cam =
          Eigen::Vector3f((col - camera.cx) / camera.fx, (row - camera.cy) / camera.fy, 1.f).normalized();
      const Eigen::Vector3f d = rotation * ray_cam;
      float t = scene.has_table ? hitTable(scene, o, d) : kNoHit;
      for (const auto& box : scene.boxes)
        t = std::min(t, hitBox(box, o, d));
      for (const auto& cyl : scene.cylinders)
        t = std::min(t, hitCylinder(cyl, o, d));
      auto& p = (*cloud)[size_t(row) * camera.width + col];
      if (!(t < camera.max_range))
      {
        p.x = p.y = p.z = nan;
        continue;
      }
      if (outlier_fraction > 0.f && unit(rng) < outlier_fraction)
        t = 0.2f + unit(rng) * std::max(0.f, t - 0.2f);
      else if (depth_noise > 0.f)
        t += depth_noise * noise(rng);
      p.getVector3fMap() = t * ray_cam;
    }
  return cloud;
}
}  // namespace synthetic
}  // namespace object_size
