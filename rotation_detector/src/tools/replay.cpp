// Runs the rotation detector core over the GelSight frames of a bag and prints one CSV line per frame:
//   frame,stamp,state,unstable,angle,confidence,cor_x,cor_y,tx,ty,method,markers_tracked,contact_markers,
//   contact_area,onset,ms,error,marker_angle,marker_sigma,imprint_angle,imprint_sigma,imprint_quality,referenced,
//   gel_texture,reference_texture,reference_in_contact,reference_retakes,edge_angle,edge_coherence
// Usage: rotation_detector_replay BAG|VIDEO [--method rigid|paper] [--topic /gelsight/image_raw] [--fps 25]
//                                 [--start FRAME] [--set NAME=VALUE]...
// A video file (.avi, .mp4, .mkv) is read frame by frame and stamped at --fps. --start skips the frames before
// FRAME (a recording that begins in contact: start where the gel is free, as a reset before a grasp would). --set
// changes one threshold of cfg/Thresholds.cfg by the nodelet's parameter name (angles in degrees where the name ends
// in _deg; out of its range: an error), e.g. --set min_contact_markers=3.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include <opencv2/videoio.hpp>

#include "rotation_detector/detector.h"
#include "rotation_detector/thresholds.h"

namespace
{
void printHeader()
{
  std::printf(
      "frame,stamp,state,unstable,angle,confidence,cor_x,cor_y,tx,ty,method,markers_tracked,"
      "contact_markers,contact_area,onset,ms,error,marker_angle,marker_sigma,imprint_angle,imprint_sigma,"
      "imprint_quality,referenced,gel_texture,reference_texture,reference_in_contact,reference_retakes,edge_angle,edge_"
      "coherence\n");
}

void printRow(rotation_detector::RotationDetector& detector, const cv::Mat& image, int frame, double stamp)
{
  const auto t0 = std::chrono::steady_clock::now();
  const rotation_detector::Result r = detector.process(image, stamp);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "%d,%.6f,%d,%d,%.6f,%.3f,%.2f,%.2f,%.2f,%.2f,%d,%d,%d,%.0f,%.6f,%.3f,%d,%.6f,%.6f,%.6f,%.6f,%.3f,%d,%.5f,"
      "%.5f,%d,%d,%.6f,%.3f\n",
      frame, stamp, static_cast<int>(r.state), r.unstable ? 1 : 0, r.angle, r.direction_confidence,
      r.center_of_rotation.x, r.center_of_rotation.y, r.translation.x, r.translation.y, static_cast<int>(r.method),
      r.markers_tracked, r.contact_markers, r.contact_area, r.onset_stamp, ms, static_cast<int>(r.error),
      r.marker_angle, r.marker_sigma, r.imprint_angle, r.imprint_sigma, r.imprint_quality, r.referenced ? 1 : 0,
      r.gel_texture, r.reference_texture, r.reference_in_contact ? 1 : 0, r.reference_retakes, r.edge_angle,
      r.edge_coherence);
}
/// The nodelet's reference parameters (read once at start, not in cfg/Thresholds.cfg).
bool setReferenceField(rotation_detector::DetectorConfig& c, const std::string& name, double value)
{
  if (name == "expected_markers")
    c.expected_markers = static_cast<int>(value);
  else if (name == "reference_max_change")
    c.reference_max_change = value;
  else if (name == "reference_max_spread")
    c.reference_max_spread = value;
  else if (name == "free_gel_texture")
    c.free_gel_texture = value;
  else if (name == "free_gel_ratio")
    c.free_gel_ratio = value;
  else
    return false;
  return true;
}

// --set NAME=VALUE: a threshold of cfg/Thresholds.cfg by the nodelet's parameter name (angles in degrees), or one of
// the reference parameters (kept in @p reference, applied to the core's configuration after the table).
bool setField(rotation_detector::ThresholdsConfig& c, std::vector<std::pair<std::string, double>>& reference,
              const std::string& assignment, std::string& error)
{
  const size_t eq = assignment.find('=');
  char* end = nullptr;
  const double value = eq == std::string::npos ? 0.0 : std::strtod(assignment.c_str() + eq + 1, &end);
  if (eq == std::string::npos || end == assignment.c_str() + eq + 1 || *end != '\0')
  {
    error = "expected NAME=NUMBER";
    return false;
  }
  const std::string name = assignment.substr(0, eq);
  rotation_detector::DetectorConfig probe;
  if (setReferenceField(probe, name, value))
  {
    reference.emplace_back(name, value);
    return true;
  }
  return rotation_detector::setThreshold(c, name, value, error);
}
struct Options
{
  std::string topic = "/gelsight/image_raw";
  double fps = 25.0;
  int start = 0;
  rotation_detector::ThresholdsConfig thresholds = rotation_detector::ThresholdsConfig::__getDefault__();
  std::vector<std::pair<std::string, double>> reference;
};

/// The options after the input path; false (with the reason on stderr) for a bad one.
bool parseOptions(int argc, char** argv, Options& o)
{
  for (int i = 2; i + 1 < argc; i += 2)
  {
    const std::string name = argv[i], value = argv[i + 1];
    std::string error;
    if (name == "--method" && value != "rigid" && value != "paper")
      error = "--method must be rigid or paper, not " + value;
    else if (name == "--method")
      o.thresholds.method = value;
    else if (name == "--topic")
      o.topic = value;
    else if (name == "--start")
      o.start = std::atoi(value.c_str());
    else if (name == "--fps")
      o.fps = std::atof(value.c_str());
    else if (name == "--set")
    {
      if (!setField(o.thresholds, o.reference, value, error))
        error = "--set " + value + ": " + error;
    }
    else
      error = "unknown option " + name;
    if (!error.empty())
    {
      std::fprintf(stderr, "%s\n", error.c_str());
      return false;
    }
  }
  return true;
}

/// Every frame of a video file from --start, stamped at --fps.
int replayVideo(const std::string& path, const rotation_detector::DetectorConfig& config, const Options& o)
{
  cv::VideoCapture video(path);
  if (!video.isOpened())
  {
    std::fprintf(stderr, "cannot open video %s\n", path.c_str());
    return 1;
  }
  rotation_detector::RotationDetector detector(config);
  printHeader();
  cv::Mat frame;
  for (int i = 0; video.read(frame); ++i)
  {
    if (i >= o.start)
    {
      printRow(detector, frame, i, i / o.fps);
    }
  }
  return 0;
}

/// Every image on --topic of a bag from --start, at its stamp; one that does not convert is said and counted.
int replayBag(const std::string& path, const rotation_detector::DetectorConfig& config, const Options& o)
{
  rosbag::Bag bag;
  try
  {
    bag.open(path, rosbag::bagmode::Read);
  }
  catch (const rosbag::BagException& e)
  {
    std::fprintf(stderr, "cannot open %s: %s\n", path.c_str(), e.what());
    return 1;
  }
  rotation_detector::RotationDetector detector(config);
  printHeader();
  int frame = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(o.topic)))
  {
    sensor_msgs::Image::ConstPtr msg = m.instantiate<sensor_msgs::Image>();
    if (!msg)
    {
      continue;
    }
    cv_bridge::CvImageConstPtr cv;
    try
    {
      cv = cv_bridge::toCvShare(msg, msg->encoding == "mono8" ? "mono8" : "bgr8");
    }
    catch (const cv_bridge::Exception& e)
    {
      std::fprintf(stderr, "frame %d: %s\n", frame, e.what());
      ++frame;
      continue;
    }
    if (frame >= o.start)
    {
      printRow(detector, cv->image, frame, msg->header.stamp.toSec());
    }
    ++frame;
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  if (argc < 2)
  {
    std::fprintf(stderr,
                 "usage: %s BAG|VIDEO [--method rigid|paper] [--topic TOPIC] [--fps FPS] [--start FRAME] "
                 "[--set NAME=VALUE]...\n",
                 argv[0]);
    return 2;
  }
  Options options;
  if (!parseOptions(argc, argv, options))
  {
    return 2;
  }
  rotation_detector::DetectorConfig config;
  std::string invalid;
  bool usable = rotation_detector::toCore(options.thresholds, config, invalid);
  for (const auto& field : options.reference)
  {
    setReferenceField(config, field.first, field.second);
  }
  if (usable)
  {
    invalid = config.validate();
    usable = invalid.empty();
  }
  if (!usable)
  {
    std::fprintf(stderr, "bad configuration: %s\n", invalid.c_str());
    return 2;
  }
  const std::string path = argv[1];
  const auto ends = [&](const char* ext) {
    return path.size() > std::strlen(ext) && path.compare(path.size() - std::strlen(ext), std::string::npos, ext) == 0;
  };
  if (ends(".avi") || ends(".mp4") || ends(".mkv"))
  {
    return replayVideo(path, config, options);
  }
  return replayBag(path, config, options);
}
