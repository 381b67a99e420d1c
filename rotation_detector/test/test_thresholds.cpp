// The one table of thresholds (cfg/Thresholds.cfg through include/rotation_detector/thresholds.h): its defaults are
// the core's, names set what they say, and bad values are refused with the name, never clamped.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <ros/ros.h>

#include "rotation_detector/thresholds.h"

namespace rotation_detector
{
namespace
{
constexpr double kRad = M_PI / 180.0;

TEST(Thresholds, DefaultsAreTheCoresDefaults)
{
  DetectorConfig from_table;
  std::string error;
  ASSERT_TRUE(toCore(ThresholdsConfig::__getDefault__(), from_table, error)) << error;
  const DetectorConfig core;
  EXPECT_EQ(from_table.estimator, core.estimator);
  EXPECT_DOUBLE_EQ(from_table.rotation_threshold, core.rotation_threshold);
  EXPECT_EQ(from_table.unstable_frames, core.unstable_frames);
  EXPECT_NEAR(from_table.unstable_marker_sigma, core.unstable_marker_sigma, 1e-15);
  EXPECT_DOUBLE_EQ(from_table.onset_angle, core.onset_angle);
  EXPECT_DOUBLE_EQ(from_table.onset_translation, core.onset_translation);
  EXPECT_EQ(from_table.onset_frames, core.onset_frames);
  EXPECT_DOUBLE_EQ(from_table.contact_threshold, core.contact_threshold);
  EXPECT_DOUBLE_EQ(from_table.contact_min_area, core.contact_min_area);
  EXPECT_EQ(from_table.soft_stable_frames, core.soft_stable_frames);
  EXPECT_EQ(from_table.hard_stable_frames, core.hard_stable_frames);
  EXPECT_DOUBLE_EQ(from_table.stable_motion, core.stable_motion);
  EXPECT_EQ(from_table.min_contact_markers, core.min_contact_markers);
  EXPECT_NEAR(from_table.contour_onset_angle, core.contour_onset_angle, 1e-15);
  EXPECT_NEAR(from_table.slip_margin, core.slip_margin, 1e-15);
  EXPECT_NEAR(from_table.slip_check_angle, core.slip_check_angle, 1e-15);
  EXPECT_DOUBLE_EQ(from_table.slip_sigmas, core.slip_sigmas);
  EXPECT_DOUBLE_EQ(from_table.min_imprint_quality, core.min_imprint_quality);
  EXPECT_NEAR(from_table.imprint_max_rate, core.imprint_max_rate, 1e-15);
  EXPECT_DOUBLE_EQ(from_table.stick_depth, core.stick_depth);
  EXPECT_DOUBLE_EQ(from_table.outlier, core.outlier);
  EXPECT_DOUBLE_EQ(from_table.loss_area_fraction, core.loss_area_fraction);
  EXPECT_DOUBLE_EQ(from_table.loss_area_rate, core.loss_area_rate);
}

TEST(Thresholds, SetByNameInDegreesAndIntegers)
{
  ThresholdsConfig c = ThresholdsConfig::__getDefault__();
  std::string error;
  ASSERT_TRUE(setThreshold(c, "slip_margin_deg", 3.5, error)) << error;
  ASSERT_TRUE(setThreshold(c, "min_contact_markers", 1000, error)) << error;
  DetectorConfig core;
  ASSERT_TRUE(toCore(c, core, error)) << error;
  EXPECT_NEAR(core.slip_margin, 3.5 * kRad, 1e-15);
  EXPECT_EQ(core.min_contact_markers, 1000);
}

TEST(Thresholds, BadValuesAreRefusedWithTheirNameAndLeaveTheTable)
{
  ThresholdsConfig c = ThresholdsConfig::__getDefault__();
  std::string error;
  EXPECT_FALSE(setThreshold(c, "onset_frames", 2.5, error));
  EXPECT_NE(error.find("integer"), std::string::npos) << error;
  EXPECT_FALSE(setThreshold(c, "rotation_threshold_deg", 90.0, error));
  EXPECT_NE(error.find("rotation_threshold_deg is 90"), std::string::npos) << error;
  EXPECT_NE(error.find("[0.5, 45]"), std::string::npos) << error;
  EXPECT_DOUBLE_EQ(c.rotation_threshold_deg, 5.0);  // unchanged, not clamped
  EXPECT_FALSE(setThreshold(c, "no_such_threshold", 1.0, error));
  EXPECT_NE(error.find("slip_margin_deg"), std::string::npos) << error;  // names what there is
  EXPECT_FALSE(setThreshold(c, "method", 1.0, error));
  c.method = "fancy";
  DetectorConfig core;
  EXPECT_FALSE(toCore(c, core, error));
  EXPECT_NE(error.find("rigid or paper"), std::string::npos) << error;
}

TEST(Thresholds, FromTheParameterServerOutOfRangeIsAnError)
{
  ros::NodeHandle pnh("~");
  ThresholdsConfig c;
  std::string error;
  ASSERT_TRUE(thresholdsFromServer(pnh, c, error)) << error;
  EXPECT_DOUBLE_EQ(c.slip_margin_deg, 2.0);
  pnh.setParam("slip_margin_deg", 4.0);
  pnh.setParam("rotation_threshold", 10.0 * kRad);  // the server's name, in rad
  ASSERT_TRUE(thresholdsFromServer(pnh, c, error)) << error;
  EXPECT_DOUBLE_EQ(c.slip_margin_deg, 4.0);
  EXPECT_NEAR(c.rotation_threshold_deg, 10.0, 1e-12);
  pnh.setParam("stick_depth", 50.0);
  EXPECT_FALSE(thresholdsFromServer(pnh, c, error));
  EXPECT_NE(error.find("~stick_depth is 50"), std::string::npos) << error;
  pnh.deleteParam("slip_margin_deg");
  pnh.deleteParam("rotation_threshold");
  pnh.deleteParam("stick_depth");
}
}  // namespace
}  // namespace rotation_detector

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_thresholds");
  return RUN_ALL_TESTS();
}
