#pragma once
/**
 * The detector's tunable thresholds, one table: cfg/Thresholds.cfg (dynamic_reconfigure). The nodelet reads them
 * from the parameter server and from reconfigure; `rotation_detector_replay --set NAME=VALUE` sets them by the same
 * names; both convert them to the core's DetectorConfig with toCore(). Names, defaults, ranges and descriptions
 * are the .cfg's; test/test_thresholds.cpp checks that its defaults are DetectorConfig's. (ROS layer: needs the
 * generated ThresholdsConfig.h; the core stays ROS-free.)
 */
#include <cmath>
#include <sstream>
#include <string>

#include <boost/any.hpp>
#include <dynamic_reconfigure/Config.h>
#include <ros/node_handle.h>

#include "rotation_detector/ThresholdsConfig.h"
#include "rotation_detector/detector.h"

namespace rotation_detector
{
/// The value of a number parameter (int or double) of `config`; false for another type.
inline bool numericValue(const ThresholdsConfig::AbstractParamDescriptionConstPtr& p, const ThresholdsConfig& config,
                         double& out)
{
  boost::any value;
  p->getValue(config, value);
  if (p->type == "double")
    out = boost::any_cast<double>(value);
  else if (p->type == "int")
    out = boost::any_cast<int>(value);
  else
    return false;
  return true;
}

/// Empty when every number of `config` lies in the table's range, else a sentence naming the first that does not.
inline std::string outOfRange(const ThresholdsConfig& config)
{
  for (const auto& p : ThresholdsConfig::__getParamDescriptions__())
  {
    double value = 0.0, low = 0.0, high = 0.0;
    if (!numericValue(p, config, value))
      continue;
    numericValue(p, ThresholdsConfig::__getMin__(), low);
    numericValue(p, ThresholdsConfig::__getMax__(), high);
    if (!(value >= low && value <= high))
    {
      std::ostringstream e;
      e << "~" << p->name << " is " << value << "; it must be in [" << low << ", " << high << "] (" << p->description
        << ")";
      return e.str();
    }
  }
  return "";
}

/// The table from the parameter server under `pnh` (~rotation_threshold, in rad as the server's, takes the place of
/// ~rotation_threshold_deg when set); false with a message naming a value outside its range (never clamped).
inline bool thresholdsFromServer(const ros::NodeHandle& pnh, ThresholdsConfig& config, std::string& error)
{
  config = ThresholdsConfig::__getDefault__();
  config.__fromServer__(pnh);
  double threshold_rad = 0.0;
  if (pnh.getParam("rotation_threshold", threshold_rad))
    config.rotation_threshold_deg = threshold_rad * 180.0 / M_PI;
  error = outOfRange(config);
  return error.empty();
}

/// Sets the number parameter `name`; false with a message for an unknown name, a text parameter, a fraction for an
/// integer, or a value outside its range (`config` is then unchanged).
inline bool setThreshold(ThresholdsConfig& config, const std::string& name, double value, std::string& error)
{
  std::string known;
  for (const auto& p : ThresholdsConfig::__getParamDescriptions__())
  {
    known += (known.empty() ? "" : ", ") + p->name;
    if (p->name != name)
      continue;
    dynamic_reconfigure::Config message;
    if (p->type == "double")
    {
      dynamic_reconfigure::DoubleParameter d;
      d.name = name;
      d.value = value;
      message.doubles.push_back(d);
    }
    else if (p->type == "int" && value == std::round(value))
    {
      dynamic_reconfigure::IntParameter i;
      i.name = name;
      i.value = static_cast<int>(value);
      message.ints.push_back(i);
    }
    else
    {
      error = name + " takes " + (p->type == "int" ? "an integer" : "a word, not a number");
      return false;
    }
    ThresholdsConfig changed = config;
    p->fromMessage(message, changed);
    error = outOfRange(changed);
    if (!error.empty())
      return false;
    config = changed;
    return true;
  }
  error = "unknown threshold '" + name + "' (cfg/Thresholds.cfg has " + known + ")";
  return false;
}

/// The table as the core's configuration (the fields it does not hold are kept from `out`); false with a message
/// naming the bad value.
inline bool toCore(const ThresholdsConfig& c, DetectorConfig& out, std::string& error)
{
  if (c.method != "rigid" && c.method != "paper")
  {
    error = "~method is '" + c.method + "'; it must be rigid or paper";
    return false;
  }
  constexpr double kRad = M_PI / 180.0;
  out.estimator = c.method == "paper" ? Estimator::kPaper : Estimator::kRigid;
  out.rotation_threshold = c.rotation_threshold_deg * kRad;
  out.unstable_frames = c.unstable_frames;
  out.unstable_marker_sigma = c.unstable_marker_sigma_deg * kRad;
  out.onset_angle = c.onset_angle_deg * kRad;
  out.onset_translation = c.onset_translation;
  out.onset_frames = c.onset_frames;
  out.contact_threshold = c.contact_threshold;
  out.contact_min_area = c.contact_min_area;
  out.soft_stable_frames = c.soft_stable_frames;
  out.hard_stable_frames = c.hard_stable_frames;
  out.stable_motion = c.stable_motion;
  out.min_contact_markers = c.min_contact_markers;
  out.contour_onset_angle = c.contour_onset_angle_deg * kRad;
  out.slip_margin = c.slip_margin_deg * kRad;
  out.slip_check_angle = c.slip_check_angle_deg * kRad;
  out.slip_sigmas = c.slip_sigmas;
  out.min_imprint_quality = c.min_imprint_quality;
  out.imprint_max_rate = c.imprint_max_rate_deg * kRad;
  out.stick_depth = c.stick_depth;
  out.outlier = c.outlier;
  out.loss_area_fraction = c.loss_area_fraction;
  out.loss_area_rate = c.loss_area_rate;
  error = out.validate();
  return error.empty();
}
}  // namespace rotation_detector
