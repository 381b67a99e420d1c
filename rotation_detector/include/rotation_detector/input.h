/**
 * @file input.h
 * @brief Raw image buffers as a transport delivers them (encoding, size, row step, bytes), checked and wrapped for
 *        RotationDetector::process(). No ROS in here: the nodelet passes a sensor_msgs/Image's fields.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "rotation_detector/detector.h"

namespace rotation_detector
{
/// An image buffer the caller owns (a sensor_msgs/Image's fields); nothing is copied by describing it.
struct RawImage
{
  std::string encoding;  ///< "bgr8", "rgb8" or "mono8" are taken; anything else is kBadEncoding
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t step = 0;  ///< bytes per row, at least width x bytes per pixel
  const uint8_t* data = nullptr;
  size_t size = 0;  ///< bytes at data; at least step x height
};

/**
 * Checks @p raw and makes @p image from it: bgr8 and mono8 as a view of raw.data (no copy: valid only as long as
 * the caller's buffer; process() keeps nothing of it), rgb8 converted to BGR (a copy).
 *
 * @return kNone; kBadEncoding (not bgr8, rgb8 or mono8), kBadSize (zero width or height, or a step shorter
 *         than a row), kTruncated (step x height more bytes than raw.size, or no data). On an error @p image is
 *         released and @p detail (optional) gets a sentence with the figures.
 */
InputError wrapImage(const RawImage& raw, cv::Mat& image, std::string* detail = nullptr);

}  // namespace rotation_detector
