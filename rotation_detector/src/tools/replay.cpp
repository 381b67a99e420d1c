// Runs the rotation detector core over the GelSight frames of a bag and prints one CSV line per frame:
//   frame,stamp,state,unstable,angle,confidence,cor_x,cor_y,tx,ty,method,markers_tracked,contact_markers,
//   contact_area,onset,ms
// Usage: rotation_detector_replay BAG [--method rigid|paper] [--topic /gelsight/image_raw]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include "rotation_detector/detector.h"

int main(int argc, char** argv)
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s BAG [--method rigid|paper] [--topic TOPIC]\n", argv[0]);
    return 2;
  }
  std::string topic = "/gelsight/image_raw";
  rotation_detector::DetectorConfig config;
  for (int i = 2; i + 1 < argc; i += 2)
  {
    if (!std::strcmp(argv[i], "--method"))
    {
      const std::string m = argv[i + 1];
      if (m != "rigid" && m != "paper")
      {
        std::fprintf(stderr, "--method must be rigid or paper, not %s\n", m.c_str());
        return 2;
      }
      config.estimator = m == "paper" ? rotation_detector::Estimator::kPaper : rotation_detector::Estimator::kRigid;
    }
    else if (!std::strcmp(argv[i], "--topic"))
    {
      topic = argv[i + 1];
    }
  }
  rosbag::Bag bag;
  try
  {
    bag.open(argv[1], rosbag::bagmode::Read);
  }
  catch (const rosbag::BagException& e)
  {
    std::fprintf(stderr, "cannot open %s: %s\n", argv[1], e.what());
    return 1;
  }
  rotation_detector::RotationDetector detector(config);
  std::printf(
      "frame,stamp,state,unstable,angle,confidence,cor_x,cor_y,tx,ty,method,markers_tracked,"
      "contact_markers,contact_area,onset,ms,error\n");
  int frame = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic)))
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
    const auto t0 = std::chrono::steady_clock::now();
    const rotation_detector::Result r = detector.process(cv->image, msg->header.stamp.toSec());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%d,%.6f,%d,%d,%.6f,%.3f,%.2f,%.2f,%.2f,%.2f,%d,%d,%d,%.0f,%.6f,%.3f,%d\n", frame,
                msg->header.stamp.toSec(), static_cast<int>(r.state), r.unstable ? 1 : 0, r.angle,
                r.direction_confidence, r.center_of_rotation.x, r.center_of_rotation.y, r.translation.x,
                r.translation.y, static_cast<int>(r.method), r.markers_tracked, r.contact_markers, r.contact_area,
                r.onset_stamp, ms, static_cast<int>(r.error));
    ++frame;
  }
  return 0;
}
