// Crop, resize and colour conversion of raw GelSight frames.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "gelsight_driver/frame_processing.h"

using gelsight_driver::FrameError;
using gelsight_driver::FramePreprocessor;
using gelsight_driver::PreprocessConfig;

namespace
{
PreprocessConfig config(double crop, int width, int height)
{
  PreprocessConfig c;
  c.crop = crop;
  c.width = width;
  c.height = height;
  return c;
}

/// Every pixel encodes its own coordinates: B = x % 256, G = y % 256, R = x / 256 + 16 * (y / 256).
cv::Mat coordinateImage(int width, int height)
{
  cv::Mat img(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
  {
    for (int x = 0; x < width; ++x)
    {
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(x % 256, y % 256, x / 256 + 16 * (y / 256));
    }
  }
  return img;
}
}  // namespace

TEST(Validate, AcceptsDefaultsAndRejectsEachBadField)
{
  EXPECT_EQ(gelsight_driver::validate(PreprocessConfig()), "");
  EXPECT_EQ(gelsight_driver::validate(config(0.0, 0, 0)), "");
  EXPECT_NE(gelsight_driver::validate(config(-0.1, 320, 240)).find("crop"), std::string::npos);
  EXPECT_NE(gelsight_driver::validate(config(0.5, 320, 240)).find("crop"), std::string::npos);
  EXPECT_NE(gelsight_driver::validate(config(0.1, -1, 240)).find("width"), std::string::npos);
  EXPECT_NE(gelsight_driver::validate(config(0.1, 320, 0)).find("both"), std::string::npos);
  EXPECT_THROW(FramePreprocessor(config(0.7, 320, 240)), std::invalid_argument);
}

TEST(CropRect, GelSightMiniFifteenPercentBorder)
{
  FramePreprocessor p(config(0.15, 320, 240));
  // 15% of 3280 = 492, of 2464 = 369.6 -> 370: the centre 2296 x 1724 remains.
  EXPECT_EQ(p.cropRect(cv::Size(3280, 2464)), cv::Rect(492, 370, 2296, 1724));
  EXPECT_EQ(p.outputSize(cv::Size(3280, 2464)), cv::Size(320, 240));
}

TEST(CropRect, ZeroCropKeepsEverything)
{
  FramePreprocessor p(config(0.0, 0, 0));
  EXPECT_EQ(p.cropRect(cv::Size(640, 480)), cv::Rect(0, 0, 640, 480));
  EXPECT_EQ(p.outputSize(cv::Size(640, 480)), cv::Size(640, 480));
}

TEST(Process, CropWithoutResizeKeepsExactlyTheCentrePixels)
{
  FramePreprocessor p(config(0.25, 0, 0));
  const cv::Mat raw = coordinateImage(400, 200);
  cv::Mat out;
  ASSERT_EQ(p.process(raw, out), FrameError::kNone);
  ASSERT_EQ(out.size(), cv::Size(200, 100));
  // Output (0, 0) is input (100, 50); output (199, 99) is input (299, 149).
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), raw.at<cv::Vec3b>(50, 100));
  EXPECT_EQ(out.at<cv::Vec3b>(99, 199), raw.at<cv::Vec3b>(149, 299));
  EXPECT_EQ(cv::norm(out, raw(cv::Rect(100, 50, 200, 100)), cv::NORM_INF), 0.0);
}

TEST(Process, ResizeMapsTheCropOntoTheOutput)
{
  FramePreprocessor p(config(0.1, 320, 240));
  cv::Mat raw(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  // A white square in the middle of the crop: it must land in the middle of the output, scaled.
  const cv::Rect crop = p.cropRect(raw.size());  // 64, 48, 512, 384
  ASSERT_EQ(crop, cv::Rect(64, 48, 512, 384));
  cv::rectangle(raw, cv::Rect(64 + 192, 48 + 144, 128, 96), cv::Scalar(255, 255, 255), cv::FILLED);
  cv::Mat out;
  ASSERT_EQ(p.process(raw, out), FrameError::kNone);
  ASSERT_EQ(out.size(), cv::Size(320, 240));
  ASSERT_EQ(out.type(), CV_8UC3);
  // Scale 320/512 = 0.625: the square spans x 120..200, y 90..150 in the output.
  EXPECT_EQ(out.at<cv::Vec3b>(120, 160), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(out.at<cv::Vec3b>(91, 121), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(out.at<cv::Vec3b>(10, 10), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(out.at<cv::Vec3b>(80, 160), cv::Vec3b(10, 20, 30));
}

TEST(Process, WritesIntoAProvidedBufferOfTheRightSize)
{
  FramePreprocessor p(config(0.15, 320, 240));
  std::vector<uint8_t> buffer(320 * 240 * 3, 0);
  cv::Mat view(240, 320, CV_8UC3, buffer.data());
  cv::Mat raw(2464, 3280, CV_8UC3, cv::Scalar(1, 2, 3));
  ASSERT_EQ(p.process(raw, view), FrameError::kNone);
  EXPECT_EQ(view.data, buffer.data());
  EXPECT_EQ(buffer[0], 1);
  EXPECT_EQ(buffer[buffer.size() - 1], 3);
}

TEST(Process, ConvertsGrayAndBgraToBgr)
{
  FramePreprocessor p(config(0.0, 0, 0));
  cv::Mat out;
  ASSERT_EQ(p.process(cv::Mat(4, 6, CV_8UC1, cv::Scalar(77)), out), FrameError::kNone);
  EXPECT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(out.at<cv::Vec3b>(2, 3), cv::Vec3b(77, 77, 77));
  ASSERT_EQ(p.process(cv::Mat(4, 6, CV_8UC4, cv::Scalar(1, 2, 3, 4)), out), FrameError::kNone);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
}

TEST(Process, RejectsBadFramesAndLeavesTheOutputAlone)
{
  FramePreprocessor p(config(0.15, 320, 240));
  cv::Mat out(240, 320, CV_8UC3, cv::Scalar(9, 9, 9));
  EXPECT_EQ(p.process(cv::Mat(), out), FrameError::kEmpty);
  EXPECT_EQ(p.process(cv::Mat(480, 640, CV_16UC3), out), FrameError::kBadDepth);
  EXPECT_EQ(p.process(cv::Mat(480, 640, CV_8UC2), out), FrameError::kBadChannels);
  EXPECT_EQ(p.process(cv::Mat(1, 8, CV_8UC3), out), FrameError::kTooSmall);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(9, 9, 9));
  EXPECT_STREQ(gelsight_driver::toString(FrameError::kBadDepth), "not 8 bits per channel");
}

TEST(Process, AnyInputSizeGivesTheConfiguredOutput)
{
  FramePreprocessor p(config(0.15, 320, 240));
  for (const cv::Size size : { cv::Size(3280, 2464), cv::Size(640, 480), cv::Size(320, 240), cv::Size(100, 60) })
  {
    cv::Mat out;
    ASSERT_EQ(p.process(cv::Mat(size, CV_8UC3, cv::Scalar(5, 6, 7)), out), FrameError::kNone) << size;
    EXPECT_EQ(out.size(), cv::Size(320, 240)) << size;
  }
}

TEST(IsBlack, MeanBelowTheLevelIsBlack)
{
  EXPECT_TRUE(gelsight_driver::isBlack(cv::Mat(24, 32, CV_8UC3, cv::Scalar(2, 3, 4)), 5.0));
  EXPECT_FALSE(gelsight_driver::isBlack(cv::Mat(24, 32, CV_8UC3, cv::Scalar(2, 3, 40)), 5.0));
  // A dark frame with the markers' light around them is not black.
  cv::Mat dark(24, 32, CV_8UC1, cv::Scalar(0));
  dark(cv::Rect(0, 0, 16, 24)).setTo(30);
  EXPECT_FALSE(gelsight_driver::isBlack(dark, 5.0));
  EXPECT_FALSE(gelsight_driver::isBlack(cv::Mat::zeros(24, 32, CV_8UC3), 0.0));
  EXPECT_FALSE(gelsight_driver::isBlack(cv::Mat(), 5.0));
}

TEST(SizeGuard, TheFirstFrameSetsTheSizeUntilReset)
{
  gelsight_driver::SizeGuard guard;
  std::string error;
  EXPECT_TRUE(guard.accept(cv::Size(320, 240), error));
  EXPECT_TRUE(guard.accept(cv::Size(320, 240), error));
  EXPECT_FALSE(guard.accept(cv::Size(160, 240), error));
  EXPECT_NE(error.find("160x240"), std::string::npos) << error;
  EXPECT_NE(error.find("320x240"), std::string::npos) << error;
  guard.reset();
  EXPECT_TRUE(guard.accept(cv::Size(160, 240), error));
}
