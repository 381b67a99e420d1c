/**
 * Rotation detector nodelet: GelSight images in (`image`), one tactile_regrasp_msgs/RotationState out per frame
 * (`rotation_state`), a lazily drawn `~debug_image`, `/diagnostics`, the `~reset` service and
 * dynamic_reconfigure of the thresholds. The algorithm is rotation_detector_core; this file converts and logs.
 *
 * Threading: the image callback, the reset service, reconfigure and the diagnostics timer may run on different
 * threads of the nodelet manager; the detector is behind mutex_.
 */
#include <array>
#include <chrono>
#include <deque>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>
#include <string>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>
#include <tactile_regrasp_msgs/RotationState.h>

#include "rotation_detector/detector.h"
#include "rotation_detector/input.h"
#include "rotation_detector/thresholds.h"

namespace rotation_detector
{
namespace enc = sensor_msgs::image_encodings;

class RotationDetectorNodelet : public nodelet::Nodelet
{
private:
  using ReconfigureServer = dynamic_reconfigure::Server<ThresholdsConfig>;

  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    ThresholdsConfig defaults;
    DetectorConfig config;
    std::string error;
    bool usable = thresholdsFromServer(pnh, defaults, error) && toCore(defaults, config, error);
    if (usable)
    {
      // The reference's validation (not on reconfigure: kept from here on).
      pnh.param("expected_markers", config.expected_markers, config.expected_markers);
      pnh.param("reference_max_change", config.reference_max_change, config.reference_max_change);
      pnh.param("reference_max_spread", config.reference_max_spread, config.reference_max_spread);
      pnh.param("free_gel_texture", config.free_gel_texture, config.free_gel_texture);
      pnh.param("free_gel_ratio", config.free_gel_ratio, config.free_gel_ratio);
      error = config.validate();
      usable = error.empty();
    }
    if (!usable)
    {
      NODELET_FATAL("Bad parameter: %s. The detector does not start; fix the parameter and reload.", error.c_str());
      return;
    }
    pnh.param("expected_rate", expected_rate_, 25.0);
    pnh.param("diagnostic_window", diagnostic_window_, 5.0);
    if (!(expected_rate_ > 0) || !(diagnostic_window_ > 0 && diagnostic_window_ <= 60))
    {
      NODELET_FATAL(
          "Bad parameter: ~expected_rate must be > 0 fps (is %g) and ~diagnostic_window in (0, 60] s (is "
          "%g). The detector does not start; fix the parameter and reload.",
          expected_rate_, diagnostic_window_);
      return;
    }
    detector_ = std::make_unique<RotationDetector>(config);

    // With the private node handle and an external mutex (a default server would land in the manager's
    // namespace, image_pipeline #357).
    reconfigure_ = std::make_unique<ReconfigureServer>(reconfigure_mutex_, pnh);
    reconfigure_->updateConfig(defaults);
    reconfigure_->setCallback([this](ThresholdsConfig& c, uint32_t) { reconfigure(c); });

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID(nh.resolveName("image"));
    updater_->add("Rotation detector", this, &RotationDetectorNodelet::diagnose);
    min_rate_ = expected_rate_ * 0.8;
    max_rate_ = expected_rate_ * 1.2;
    input_diagnostic_ = std::make_unique<diagnostic_updater::TopicDiagnostic>(
        nh.resolveName("image"), *updater_, diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.0, 10),
        diagnostic_updater::TimeStampStatusParam(-1.0, 1.0));
    // The updater publishes once its ~diagnostic_period (1 s) has passed since the last time; polled at the same
    // period, a tick a hair early skipped a whole period (0.5 Hz). Poll it ten times as often.
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.1), [this](const ros::WallTimerEvent&) { updater_->update(); });
    watchdog_ = nh.createWallTimer(ros::WallDuration(2.0), [this](const ros::WallTimerEvent&) { watchdog(); });

    reset_service_ = pnh.advertiseService("reset", &RotationDetectorNodelet::onReset, this);
    state_publisher_ = nh.advertise<tactile_regrasp_msgs::RotationState>("rotation_state", 10);
    image_transport::ImageTransport private_it(pnh);
    debug_publisher_ = private_it.advertise("debug_image", 1);
    // The detector keeps temporal state (reference, tracks): it always subscribes, never lazily.
    image_transport::ImageTransport it(nh);
    int queue = 30;
    pnh.param("queue_size", queue, queue);
    subscriber_ = it.subscribe("image", queue, &RotationDetectorNodelet::onImage, this);
    NODELET_INFO("Rotation detector (%s) listening on %s", defaults.method.c_str(), subscriber_.getTopic().c_str());
  }

  /// The reconfigure values as the core's configuration, the rest kept from the running one.
  bool toCore(const ThresholdsConfig& c, DetectorConfig& out, std::string& error) const
  {
    out = detector_ ? detector_->config() : DetectorConfig();
    return rotation_detector::toCore(c, out, error);
  }

  void reconfigure(ThresholdsConfig& c)
  {
    DetectorConfig config;
    std::string error;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!toCore(c, config, error))
    {
      NODELET_ERROR("Reconfigure refused: %s; keeping the previous values", error.c_str());
      return;
    }
    detector_->setConfig(config);
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    detector_->reset();
    res.success = true;
    res.message = "contact forgotten; a new reference is taken from the next frames (keep the gel free)";
    return true;
  }

  void onImage(const sensor_msgs::ImageConstPtr& msg)
  {
    last_image_ = ros::WallTime::now();
    // Checked against its encoding, size and step, then wrapped without a copy (rgb8 is converted): the core
    // keeps nothing of the message once process() returns.
    RawImage raw;
    raw.encoding = msg->encoding;
    raw.width = msg->width;
    raw.height = msg->height;
    raw.step = msg->step;
    raw.data = msg->data.data();
    raw.size = msg->data.size();
    cv::Mat image;
    std::string detail;
    const InputError wrapped = wrapImage(raw, image, &detail);

    std::lock_guard<std::mutex> lock(mutex_);
    if (wrapped != InputError::kNone)
    {
      reject(wrapped, detail);
      NODELET_ERROR_THROTTLE(5.0,
                             "Dropped an image on %s: %s. Fix the publisher: bgr8, rgb8 or mono8 with step x height "
                             "bytes of data (see /diagnostics for the counts)",
                             subscriber_.getTopic().c_str(), detail.c_str());
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = detector_->process(image, msg->header.stamp.toSec());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ms_mean_ = ms_mean_ <= 0 ? ms : 0.95 * ms_mean_ + 0.05 * ms;
    if (r.error != InputError::kNone)
    {
      reject(r.error, std::string(toString(r.error)) + " (" + std::to_string(image.cols) + "x" +
                          std::to_string(image.rows) + " " + msg->encoding + ")");
      NODELET_WARN_THROTTLE(5.0, "Dropped a frame on %s: %s; check the GelSight's LEDs, lens and exposure",
                            subscriber_.getTopic().c_str(), toString(r.error));
      return;
    }
    // The input rate counts processed frames only (rejected ones are counted per cause above).
    input_diagnostic_->tick(msg->header.stamp);
    ++processed_;
    last_processed_ = std::chrono::steady_clock::now();
    if (r.reference_error != ReferenceError::kNone)
    {
      NODELET_WARN_THROTTLE(2.0,
                            "Reference refused on %s (%d since the reset): %s: %s. Keep the gel free and still; it is "
                            "retaken from the next frames (NO_CONTACT, 0 markers tracked until then)",
                            subscriber_.getTopic().c_str(), r.reference_refusals, toString(r.reference_error),
                            r.reference_detail.c_str());
    }
    else if (r.referenced && !last_.referenced && r.reference_refusals > 0)
    {
      NODELET_INFO("Reference taken on %s after %d refused: %zu markers", subscriber_.getTopic().c_str(),
                   r.reference_refusals, detector_->tracks().size());
    }
    if (r.reference_retakes > last_.reference_retakes)
    {
      NODELET_WARN(
          "Reference retaken on %s: %s. It was taken while something touched the gel (a start or a reset "
          "in contact); reset the detector with the gel free to avoid it",
          subscriber_.getTopic().c_str(), r.reference_note.c_str());
    }
    else if (r.referenced && r.reference_in_contact && !(last_.referenced && last_.reference_in_contact))
    {
      NODELET_WARN(
          "The reference on %s looks pressed (texture %.4f, a free gel reads under %.4f, ~free_gel_texture): "
          "contacts are measured against it until the gel comes free, then it is retaken; reset the detector "
          "with the gel free",
          subscriber_.getTopic().c_str(), r.reference_texture, detector_->config().free_gel_texture);
    }
    if (r.rereferenced)
    {
      ++size_changes_;
      last_size_change_time_ = last_processed_;
      last_size_change_ = std::to_string(image.cols) + "x" + std::to_string(image.rows);
      NODELET_WARN(
          "The image size on %s changed to %dx%d: contact forgotten, taking a new reference (keep the gel "
          "free); a camera that changes its size mid-grasp needs a fixed ~width/~height in its driver",
          subscriber_.getTopic().c_str(), image.cols, image.rows);
    }
    last_ = r;
    state_publisher_.publish(toMessage(r, msg->header));
    if (debug_publisher_.getNumSubscribers() > 0)
    {
      publishDebug(image, r, msg->header);
    }
  }

  static ros::Time toTime(double seconds) { return seconds > 0 ? ros::Time(seconds) : ros::Time(); }

  static tactile_regrasp_msgs::RotationStatePtr toMessage(const Result& r, const std_msgs::Header& header)
  {
    auto m = boost::make_shared<tactile_regrasp_msgs::RotationState>();
    m->header = header;
    m->state = static_cast<uint8_t>(r.state);
    m->unstable = r.unstable;
    m->angle = r.angle;
    m->direction_confidence = r.direction_confidence;
    m->center_of_rotation.x = r.center_of_rotation.x;
    m->center_of_rotation.y = r.center_of_rotation.y;
    m->translation.x = r.translation.x;
    m->translation.y = r.translation.y;
    m->method = static_cast<uint8_t>(r.method);
    m->markers_tracked = r.markers_tracked;
    m->contact_markers = r.contact_markers;
    m->contact_area = r.contact_area;
    m->contact_stamp = toTime(r.contact_stamp);
    m->stable_stamp = toTime(r.stable_stamp);
    m->onset_stamp = toTime(r.onset_stamp);
    m->reference_in_contact = r.reference_in_contact;
    return m;
  }

  /// Markers (green found, red lost), flow since stable contact (yellow), contact outline (cyan), centre of
  /// rotation (magenta) and the state.
  void publishDebug(const cv::Mat& image, const Result& r, const std_msgs::Header& header)
  {
    cv_bridge::CvImage out(header, enc::BGR8);
    if (image.channels() == 1)
      cv::cvtColor(image, out.image, cv::COLOR_GRAY2BGR);
    else
      out.image = image.clone();
    std::vector<std::vector<cv::Point>> contours;
    if (!detector_->contactMask().empty())
    {
      cv::findContours(detector_->contactMask().clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(out.image, contours, -1, cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
    }
    const auto& tracks = detector_->tracks();
    for (const auto& t : tracks)
    {
      cv::circle(out.image, t.position, 3, t.found ? cv::Scalar(0, 220, 0) : cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    }
    const auto& stable = detector_->stablePositions();
    for (int id : detector_->contactIds())
    {
      if (id < static_cast<int>(stable.size()) && tracks[id].found)
      {
        const cv::Point2d tip = stable[id] + 3.0 * (tracks[id].position - stable[id]);
        cv::arrowedLine(out.image, stable[id], tip, cv::Scalar(0, 255, 255), 1, cv::LINE_AA, 0, 0.3);
      }
    }
    if (r.state == State::kRotating)
    {
      cv::drawMarker(out.image, r.center_of_rotation, cv::Scalar(255, 0, 255), cv::MARKER_CROSS, 12, 2);
    }
    char text[128];
    std::snprintf(text, sizeof(text), "%s %+.1f deg%s", toString(r.state), r.angle * 180.0 / M_PI,
                  r.unstable ? " UNSTABLE" : "");
    cv::putText(out.image, text, cv::Point(5, 15), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                r.unstable ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    debug_publisher_.publish(out.toImageMsg());
  }

  void watchdog()
  {
    if (!last_image_.isZero() && (ros::WallTime::now() - last_image_).toSec() > 2.0)
    {
      NODELET_WARN_THROTTLE(10.0, "No image received on %s for %.0f s; is the GelSight driver publishing?",
                            subscriber_.getTopic().c_str(), (ros::WallTime::now() - last_image_).toSec());
    }
  }

  /// Counts a dropped frame under its cause (mutex_ held).
  void reject(InputError cause, const std::string& detail)
  {
    ++rejected_[static_cast<size_t>(cause)];
    last_rejection_ = detail;
    recent_rejections_.emplace_back(std::chrono::steady_clock::now(), cause);
    if (recent_rejections_.size() > 100000)
      recent_rejections_.pop_front();
  }

  /// Frames rejected within the last ~diagnostic_window seconds: WARN naming each cause and its count, ERROR when
  /// no frame at all was processed in that time; a size change in it: WARN (mutex_ held).
  void diagnoseInput(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    const auto now = std::chrono::steady_clock::now();
    const auto since = now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(diagnostic_window_));
    while (!recent_rejections_.empty() && recent_rejections_.front().first < since)
      recent_rejections_.pop_front();
    std::array<uint64_t, kCauses> counts{};
    for (const auto& r : recent_rejections_)
      ++counts[static_cast<size_t>(r.second)];
    std::ostringstream causes;
    for (size_t i = 0; i < counts.size(); ++i)
    {
      if (counts[i] > 0)
        causes << (causes.tellp() > 0 ? ", " : "") << counts[i] << " " << toString(static_cast<InputError>(i));
    }
    if (!recent_rejections_.empty())
    {
      const bool none_processed = processed_ == 0 || last_processed_ < since;
      std::ostringstream m;
      m << recent_rejections_.size() << " frames rejected in the last " << diagnostic_window_ << " s"
        << (none_processed ? ", none processed" : "") << ": " << causes.str() << "; last: " << last_rejection_;
      stat.mergeSummary(
          none_processed ? diagnostic_msgs::DiagnosticStatus::ERROR : diagnostic_msgs::DiagnosticStatus::WARN, m.str());
    }
    if (size_changes_ > 0 && last_size_change_time_ >= since)
    {
      stat.mergeSummaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                         "image size changed to %s (%llu times in all): contact forgotten, new reference",
                         last_size_change_.c_str(), static_cast<unsigned long long>(size_changes_));
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const int total = static_cast<int>(detector_->tracks().size());
    if (last_.reference_error != ReferenceError::kNone)
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                    "reference refused (%d since the reset), %s: %s; keep the gel free and still, it is retaken from "
                    "the next frames",
                    last_.reference_refusals, toString(last_.reference_error), last_.reference_detail.c_str());
    }
    else if (!last_.referenced)
    {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "taking the reference (keep the gel free)");
    }
    else if (last_.reference_in_contact)
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                    "the reference looks pressed (texture %.4f over free_gel_texture %.4f): taken while something "
                    "touched; retaken when the gel comes free",
                    last_.reference_texture, detector_->config().free_gel_texture);
    }
    else if (total > 0 && last_.markers_tracked < total / 2)
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "only %d of %d markers tracked", last_.markers_tracked,
                    total);
    }
    else
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%s", toString(last_.state));
    }
    stat.add("state", toString(last_.state));
    stat.add("unstable", last_.unstable);
    stat.add("angle (deg)", last_.angle * 180.0 / M_PI);
    stat.add("markers tracked", last_.markers_tracked);
    stat.add("markers in the reference", total);
    stat.add("reference", last_.referenced ? std::string("valid")
                          : last_.reference_error != ReferenceError::kNone
                              ? std::string("refused: ") + toString(last_.reference_error)
                              : std::string("being taken"));
    stat.add("references refused since the reset", last_.reference_refusals);
    stat.add("reference texture", last_.reference_texture);
    stat.add("gel texture", last_.gel_texture);
    stat.add("references retaken since the reset (the gel came free)", last_.reference_retakes);
    stat.add("last reference retaken", last_.reference_note.empty() ? std::string("never") : last_.reference_note);
    stat.add("contact markers", last_.contact_markers);
    diagnoseInput(stat);
    stat.add("processing time (ms per frame)", ms_mean_);
    stat.add("frames processed", processed_);
    stat.add("frames dropped", std::accumulate(rejected_.begin(), rejected_.end(), uint64_t{ 0 }));
    for (size_t i = 1; i < rejected_.size(); ++i)
    {
      stat.add(std::string("rejected: ") + toString(static_cast<InputError>(i)), rejected_[i]);
    }
    stat.add("last rejected frame", last_rejection_.empty() ? std::string("none") : last_rejection_);
    stat.add("image size changes", size_changes_);
  }

  std::unique_ptr<RotationDetector> detector_;
  std::mutex mutex_;
  Result last_;
  double ms_mean_ = 0.0;
  uint64_t processed_ = 0;
  std::chrono::steady_clock::time_point last_processed_, last_size_change_time_;
  static constexpr size_t kCauses = static_cast<size_t>(InputError::kTruncated) + 1;
  std::array<uint64_t, kCauses> rejected_{};  // per InputError, in all
  std::deque<std::pair<std::chrono::steady_clock::time_point, InputError>> recent_rejections_;
  std::string last_rejection_;
  uint64_t size_changes_ = 0;
  std::string last_size_change_;
  double diagnostic_window_ = 5.0;
  ros::WallTime last_image_;

  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<ReconfigureServer> reconfigure_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<diagnostic_updater::TopicDiagnostic> input_diagnostic_;
  double expected_rate_ = 25.0, min_rate_ = 20.0, max_rate_ = 30.0;
  ros::WallTimer diagnostics_timer_, watchdog_;
  ros::ServiceServer reset_service_;
  ros::Publisher state_publisher_;
  image_transport::Publisher debug_publisher_;
  image_transport::Subscriber subscriber_;
};

}  // namespace rotation_detector

#include <pluginlib/class_list_macros.hpp>
PLUGINLIB_EXPORT_CLASS(rotation_detector::RotationDetectorNodelet, nodelet::Nodelet)
