/**
 * Object size nodelet: an RGB-D cloud in (`points`), the object on the table out (`object`,
 * tactile_regrasp_msgs/ObjectDimensions, in `~target_frame`), `~markers` (box, principal axis, centre),
 * `~object_points` and `~table_points` while subscribed, and `/diagnostics`. The algorithm is object_size_core;
 * this file checks and converts the cloud, transforms the result with tf2 and logs.
 *
 * Threading: the cloud callback, reconfigure and the diagnostics timer may run on different threads of the nodelet
 * manager; the settings and the last status are behind mutexes, held only to copy them, never while a cloud is
 * measured (the estimator is stateless and built per cloud from a copy). A cloud takes tens of ms, so the queue is
 * short (`~queue_size`, 1): a newer cloud replaces one waiting, none piles up.
 */
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <pcl/common/io.h>
#include <pcl_conversions/pcl_conversions.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tactile_regrasp_msgs/ObjectDimensions.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "object_size/ObjectSizeConfig.h"
#include "object_size/estimator.h"

namespace object_size
{
using tactile_regrasp_msgs::ObjectDimensions;

namespace
{
constexpr double kDeg = M_PI / 180.0;

bool readVector(const ros::NodeHandle& pnh, const std::string& name, Eigen::Vector3f& out, std::string& error)
{
  std::vector<double> v;
  if (!pnh.getParam(name, v))
  {
    return true;  // absent: keep the default
  }
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
  {
    error = "~" + name + " must be a list of 3 finite numbers [x, y, z]";
    return false;
  }
  out = Eigen::Vector3f(v[0], v[1], v[2]);
  return true;
}
}  // namespace

class ObjectSizeNodelet : public nodelet::Nodelet
{
private:
  using ReconfigureServer = dynamic_reconfigure::Server<ObjectSizeConfig>;

  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();

    std::string error;
    Params p;
    pnh.param<std::string>("target_frame", target_frame_, "");
    pnh.param<std::string>("up_frame", up_frame_, "");
    pnh.param("tf_timeout", tf_timeout_, 0.3);
    if (!readVector(pnh, "up", p.up, error) || !readVector(pnh, "workspace_min", p.workspace_min, error) ||
        !readVector(pnh, "workspace_max", p.workspace_max, error) ||
        !readVector(pnh, "target_point", target_point_, error))
    {
      NODELET_FATAL("Bad parameter: %s. The size estimator does not start; fix the parameter and reload.",
                    error.c_str());
      return;
    }
    use_target_point_ = pnh.hasParam("target_point");
    up_param_ = p.up;
    pnh.param("auto_up", p.auto_up, p.auto_up);
    pnh.param("min_plane_points", p.min_plane_points, p.min_plane_points);
    pnh.param("smooth_neighbours", p.smooth_neighbours, p.smooth_neighbours);
    pnh.param("edge_margin", p.edge_margin, p.edge_margin);

    // The reconfigurable ones, by cfg/ObjectSize.cfg's names and defaults (one table); Params::validate() judges them.
    ObjectSizeConfig defaults = ObjectSizeConfig::__getDefault__();
    defaults.__fromServer__(pnh);
    base_params_ = p;
    Params full;
    if (!toParams(defaults, full, error))
    {
      NODELET_FATAL("Bad parameter: %s. The size estimator does not start; fix the parameter and reload.",
                    error.c_str());
      return;
    }
    params_ = full;

    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);

    // With the private node handle and an external mutex (a default server would land in the manager's
    // namespace, image_pipeline #357).
    reconfigure_ = std::make_unique<ReconfigureServer>(reconfigure_mutex_, pnh);
    reconfigure_->updateConfig(defaults);
    reconfigure_->setCallback([this](ObjectSizeConfig& c, uint32_t) { reconfigure(c); });

    startDiagnostics(nh, pnh);
    object_publisher_ = nh.advertise<ObjectDimensions>("object", 5);
    marker_publisher_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 2);
    object_points_publisher_ = pnh.advertise<sensor_msgs::PointCloud2>("object_points", 2);
    table_points_publisher_ = pnh.advertise<sensor_msgs::PointCloud2>("table_points", 2);
    int queue = 1;
    pnh.param("queue_size", queue, queue);
    // Always subscribed: the output is cheap to ignore, and a planner asks for it without subscribing first.
    subscriber_ = nh.subscribe("points", std::max(1, queue), &ObjectSizeNodelet::onCloud, this);
    NODELET_INFO("Measuring the object in %s (target frame %s, method %s)", nh.resolveName("points").c_str(),
                 target_frame_.empty() ? "of the cloud" : target_frame_.c_str(), defaults.method.c_str());
  }

  /// /diagnostics: the estimator's status and the input rate (~expected_rate, 5 Hz: OK from half to twice it).
  void startDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh)
  {
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID(nh.resolveName("points"));
    updater_->add("Object size", this, &ObjectSizeNodelet::diagnose);
    pnh.param("expected_rate", expected_rate_, 5.0);
    min_rate_ = expected_rate_ * 0.5;
    max_rate_ = expected_rate_ * 2.0;
    input_diagnostic_ = std::make_unique<diagnostic_updater::TopicDiagnostic>(
        nh.resolveName("points"), *updater_, diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.1, 10),
        diagnostic_updater::TimeStampStatusParam(-1.0, 5.0));
    // The updater publishes once its ~diagnostic_period (1 s) has passed since the last time; polled at the same
    // period, a tick a hair early skipped a whole period (0.5 Hz). Poll it ten times as often.
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.1), [this](const ros::WallTimerEvent&) { updater_->update(); });
  }

  /// The reconfigurable settings on top of the start-up ones; false with a sentence naming the bad one.
  bool toParams(const ObjectSizeConfig& c, Params& p, std::string& error) const
  {
    p = base_params_;
    if (c.method == "extent")
    {
      p.method = Method::kExtent;
    }
    else if (c.method == "paper")
    {
      p.method = Method::kPaper;
    }
    else
    {
      error = "~method must be extent or paper, not '" + c.method + "'";
      return false;
    }
    p.voxel_leaf = c.voxel_leaf;
    p.plane_distance = c.plane_distance;
    p.max_tilt = c.max_tilt_deg * kDeg;
    p.min_height = c.min_height;
    p.max_height = c.max_height;
    p.cluster_tolerance = c.cluster_tolerance;
    p.min_cluster_size = c.min_cluster_size;
    p.max_cluster_size = c.max_cluster_size;
    p.extent_low = c.extent_low;
    p.extent_high = c.extent_high;
    error = p.validate();
    return error.empty();
  }

  void reconfigure(const ObjectSizeConfig& c)
  {
    Params p;
    std::string error;
    if (!toParams(c, p, error))
    {
      NODELET_ERROR("Reconfigure rejected: %s; keeping the previous settings.", error.c_str());
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    params_ = p;
  }

  /// Validates the message itself (fields, sizes) before PCL touches it.
  static std::string checkCloud(const sensor_msgs::PointCloud2& msg)
  {
    std::vector<std::string> names;
    for (const auto& f : msg.fields)
    {
      names.push_back(f.name);
    }
    std::string error = checkXyzFields(names);
    if (!error.empty())
    {
      return error;
    }
    for (const auto& f : msg.fields)
    {
      if ((f.name == "x" || f.name == "y" || f.name == "z") &&
          (f.datatype != sensor_msgs::PointField::FLOAT32 || f.offset + 4 > msg.point_step))
      {
        return "field " + f.name + " must be FLOAT32 inside point_step";
      }
    }
    if (msg.is_bigendian)
    {
      return "is_bigendian is set: big-endian clouds are not supported (the numbers would be read byte-swapped)";
    }
    const uint64_t expected = static_cast<uint64_t>(msg.row_step) * msg.height;
    if (msg.row_step < static_cast<uint64_t>(msg.width) * msg.point_step || msg.data.size() < expected)
    {
      return "data size " + std::to_string(msg.data.size()) + " does not match width " + std::to_string(msg.width) +
             " x height " + std::to_string(msg.height) + " x point_step " + std::to_string(msg.point_step) +
             " (row_step " + std::to_string(msg.row_step) + ")";
    }
    return "";
  }

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg)
  {
    const std::string bad = checkCloud(*msg);
    if (!bad.empty())
    {
      NODELET_ERROR_THROTTLE(5.0, "Dropped a cloud on %s: %s. Is it a sensor_msgs/PointCloud2 of points in metres?",
                             subscriber_.getTopic().c_str(), bad.c_str());
      drop(diagnostic_msgs::DiagnosticStatus::ERROR, "bad cloud: " + bad);
      return;
    }
    // The input rate counts the clouds that can be measured, not the dropped ones.
    input_diagnostic_->tick(msg->header.stamp);
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::fromROSMsg(*msg, *cloud);
    const std::string out_frame = target_frame_.empty() ? msg->header.frame_id : target_frame_;
    Eigen::Isometry3d cloud_to_target = Eigen::Isometry3d::Identity();
    Params p;
    if (!cloudParams(msg->header, out_frame, cloud_to_target, p))
    {
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = ObjectSizeEstimator(p).estimate(cloud);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r.hasObject())
    {
      NODELET_WARN_THROTTLE(5.0, "No object measured in the cloud on %s: %s", subscriber_.getTopic().c_str(),
                            r.message.c_str());
      setStatus(diagnostic_msgs::DiagnosticStatus::WARN, std::string(toString(r.status)) + ": " + r.message, ms);
      publishPoints(*cloud, r, msg->header);
      return;
    }
    if (r.status == Status::kObjectAtEdge)
    {
      NODELET_WARN_THROTTLE(5.0, "The object touches the edge of the %s: its size may be cut short (%s)",
                            r.at_image_border ? "image" : "workspace box", r.message.c_str());
    }
    const ObjectDimensions out = toMessage(r, msg->header.stamp, out_frame, cloud_to_target);
    object_publisher_.publish(out);
    setStatus(r.status == Status::kOk ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN,
              r.message, ms, &out);
    publishMarkers(out);
    publishPoints(*cloud, r, msg->header);
  }

  /// This cloud's settings: the configured ones with its up direction and target point, which need cloud -> target
  /// (and cloud -> up frame) from tf; false (said, counted as dropped) without them or when they do not validate.
  bool cloudParams(const std_msgs::Header& header, const std::string& out_frame, Eigen::Isometry3d& cloud_to_target,
                   Params& p)
  {
    const std::string& cloud_frame = header.frame_id;
    if (out_frame != cloud_frame && !lookup(out_frame, cloud_frame, header.stamp, cloud_to_target))
    {
      return false;
    }
    Eigen::Vector3f up = up_param_;
    if (!up_frame_.empty())
    {
      Eigen::Isometry3d cloud_to_up = Eigen::Isometry3d::Identity();
      if (up_frame_ != cloud_frame && !lookup(up_frame_, cloud_frame, header.stamp, cloud_to_up))
      {
        return false;
      }
      // +z of up_frame expressed in the cloud frame.
      up = (cloud_to_up.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      p = params_;
    }
    p.up = up;
    p.use_target_point = use_target_point_;
    if (use_target_point_)
    {
      p.target_point = (cloud_to_target.inverse() * target_point_.cast<double>()).cast<float>();
    }
    const std::string invalid = p.validate();
    if (invalid.empty())
    {
      return true;
    }
    NODELET_ERROR_THROTTLE(5.0, "Cannot measure the cloud on %s: %s (check up_frame / up)",
                           subscriber_.getTopic().c_str(), invalid.c_str());
    drop(diagnostic_msgs::DiagnosticStatus::ERROR, invalid);
    return false;
  }

  /// The result in the target frame; the table plane n . p + d = 0 too (n' = R n, d' = d - n' . t).
  static ObjectDimensions toMessage(const Result& r, const ros::Time& stamp, const std::string& frame,
                                    const Eigen::Isometry3d& cloud_to_target)
  {
    ObjectDimensions out;
    out.header.stamp = stamp;
    out.header.frame_id = frame;
    out.length = r.length;
    out.width = r.width;
    out.height = r.height;
    out.num_points = r.num_points;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = r.orientation.cast<double>().normalized().toRotationMatrix();
    pose.translation() = r.position.cast<double>();
    out.pose = tf2::toMsg(cloud_to_target * pose);
    const Eigen::Vector3d n = cloud_to_target.linear() * r.plane.head<3>().cast<double>();
    const double d = r.plane[3] - n.dot(cloud_to_target.translation());
    out.table_plane = { n.x(), n.y(), n.z(), d };
    return out;
  }

  bool lookup(const std::string& target, const std::string& source, const ros::Time& stamp, Eigen::Isometry3d& out)
  {
    try
    {
      out = tf2::transformToEigen(tf_buffer_->lookupTransform(target, source, stamp, ros::Duration(tf_timeout_)));
      return true;
    }
    catch (const tf2::TransformException& e)
    {
      NODELET_WARN_THROTTLE(5.0, "No transform from %s to %s within %.2f s (%s); is the robot's tf published?",
                            source.c_str(), target.c_str(), tf_timeout_, e.what());
      drop(diagnostic_msgs::DiagnosticStatus::WARN, "no transform from " + source + " to " + target);
      return false;
    }
  }

  void publishMarkers(const ObjectDimensions& o)
  {
    if (marker_publisher_.getNumSubscribers() == 0)
    {
      return;
    }
    visualization_msgs::MarkerArray array;
    visualization_msgs::Marker m;
    m.header = o.header;
    m.ns = "object";
    m.action = visualization_msgs::Marker::ADD;
    m.lifetime = ros::Duration(2.0);
    m.pose = o.pose;
    m.id = 0;
    m.type = visualization_msgs::Marker::CUBE;
    m.scale.x = std::max(o.length, 1e-3);
    m.scale.y = std::max(o.width, 1e-3);
    m.scale.z = std::max(o.height, 1e-3);
    m.color.r = 0.1f;
    m.color.g = 0.8f;
    m.color.b = 0.3f;
    m.color.a = 0.4f;
    array.markers.push_back(m);
    // The principal axis: an arrow from the centre along +x, half the length.
    m.id = 1;
    m.type = visualization_msgs::Marker::ARROW;
    m.scale.x = std::max(0.5 * o.length, 1e-3);
    m.scale.y = 0.008;
    m.scale.z = 0.008;
    m.color.r = 1.0f;
    m.color.g = 0.2f;
    m.color.b = 0.2f;
    m.color.a = 1.0f;
    array.markers.push_back(m);
    m.id = 2;
    m.type = visualization_msgs::Marker::SPHERE;
    m.scale.x = m.scale.y = m.scale.z = 0.015;
    m.color.r = 1.0f;
    m.color.g = 0.0f;
    m.color.b = 1.0f;
    array.markers.push_back(m);
    marker_publisher_.publish(array);
  }

  void publishPoints(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Result& r, const std_msgs::Header& header)
  {
    const auto publish = [&](ros::Publisher& pub, const std::vector<int>& indices)
    {
      if (pub.getNumSubscribers() == 0)
      {
        return;
      }
      pcl::PointCloud<pcl::PointXYZ> part;
      pcl::copyPointCloud(cloud, indices, part);
      auto out = boost::make_shared<sensor_msgs::PointCloud2>();
      pcl::toROSMsg(part, *out);
      out->header = header;
      pub.publish(out);
    };
    publish(object_points_publisher_, r.object_indices);
    publish(table_points_publisher_, r.table_indices);
  }

  void setStatus(uint8_t level, const std::string& message, double ms = -1.0, const ObjectDimensions* o = nullptr)
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    level_ = level;
    message_ = message;
    if (ms >= 0.0)
    {
      ms_ = ms;
    }
    has_object_ = o != nullptr;
    if (o)
    {
      last_ = *o;
    }
  }

  /// A cloud dropped unmeasured: the status says so, and stays at @p level for kDropHold s (later clouds that are
  /// fine do not hide it).
  void drop(uint8_t level, const std::string& cause)
  {
    setStatus(level, cause);
    std::lock_guard<std::mutex> lock(status_mutex_);
    ++dropped_;
    drop_level_ = level;
    last_drop_ = cause;
    drop_time_ = std::chrono::steady_clock::now();
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (message_.empty())
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "no cloud received on %s yet; is the camera publishing?",
                    subscriber_.getTopic().c_str());
      return;
    }
    stat.summary(level_, message_);
    const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - drop_time_).count();
    if (dropped_ > 0 && since < kDropHold)
    {
      stat.summary(std::max(level_, drop_level_),
                   message_ + "; " + std::to_string(dropped_) + " clouds dropped, the last " +
                       std::to_string(static_cast<int>(since)) + " s ago: " + last_drop_);
    }
    stat.add("clouds dropped", dropped_);
    stat.add("last drop", last_drop_);
    stat.add("ms per cloud", ms_);
    stat.add("target frame", target_frame_.empty() ? std::string("(the cloud's)") : target_frame_);
    if (has_object_)
    {
      stat.add("length (m)", last_.length);
      stat.add("width (m)", last_.width);
      stat.add("height (m)", last_.height);
      stat.add("points", last_.num_points);
    }
  }

  std::mutex mutex_;  // params_
  Params params_;     // the start-up settings with the reconfigured ones
  Params base_params_;
  Eigen::Vector3f up_param_ = Eigen::Vector3f(0.f, 0.f, -1.f);
  Eigen::Vector3f target_point_ = Eigen::Vector3f::Zero();
  bool use_target_point_ = false;
  std::string target_frame_, up_frame_;
  double tf_timeout_ = 0.3;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;

  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<ReconfigureServer> reconfigure_;

  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<diagnostic_updater::TopicDiagnostic> input_diagnostic_;
  double expected_rate_ = 5.0, min_rate_ = 2.5, max_rate_ = 10.0;
  ros::WallTimer diagnostics_timer_;
  std::mutex status_mutex_;  // level_, message_, ms_, last_
  uint8_t level_ = diagnostic_msgs::DiagnosticStatus::OK;
  std::string message_;
  double ms_ = 0.0;
  bool has_object_ = false;
  ObjectDimensions last_;
  uint64_t dropped_ = 0;  // clouds dropped unmeasured (malformed, no tf, bad settings)
  uint8_t drop_level_ = diagnostic_msgs::DiagnosticStatus::OK;
  std::string last_drop_;
  std::chrono::steady_clock::time_point drop_time_;
  /// s: how long a dropped cloud keeps /diagnostics at its level.
  static constexpr double kDropHold = 10.0;

  ros::Subscriber subscriber_;
  ros::Publisher object_publisher_, marker_publisher_, object_points_publisher_, table_points_publisher_;

public:
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};
}  // namespace object_size

#include <pluginlib/class_list_macros.hpp>
PLUGINLIB_EXPORT_CLASS(object_size::ObjectSizeNodelet, nodelet::Nodelet)
