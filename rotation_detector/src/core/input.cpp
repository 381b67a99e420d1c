#include "rotation_detector/input.h"

#include <sstream>

#include <opencv2/imgproc.hpp>

namespace rotation_detector
{
InputError wrapImage(const RawImage& raw, cv::Mat& image, std::string* detail)
{
  image.release();
  std::ostringstream why;
  InputError error = InputError::kNone;
  int channels = 0;
  if (raw.encoding == "bgr8" || raw.encoding == "rgb8")
  {
    channels = 3;
  }
  else if (raw.encoding == "mono8")
  {
    channels = 1;
  }
  // 64 bits: step x height of a 32-bit step and height cannot overflow.
  const uint64_t row = static_cast<uint64_t>(raw.width) * channels;
  const uint64_t needed = static_cast<uint64_t>(raw.step) * raw.height;
  if (channels == 0)
  {
    error = InputError::kBadEncoding;
    why << "encoding '" << raw.encoding << "'; the detector takes bgr8, rgb8 or mono8";
  }
  else if (raw.width == 0 || raw.height == 0 || raw.step < row || raw.width > 65535 || raw.height > 65535)
  {
    error = InputError::kBadSize;
    why << raw.encoding << " " << raw.width << "x" << raw.height << " with a step of " << raw.step
        << " bytes; a row needs " << row << " and each side must be in [1, 65535]";
  }
  else if (raw.data == nullptr || needed > raw.size)
  {
    error = InputError::kTruncated;
    why << raw.encoding << " " << raw.width << "x" << raw.height << ": step " << raw.step << " x height " << raw.height
        << " = " << needed << " bytes, but the data holds " << (raw.data ? raw.size : 0);
  }
  if (error != InputError::kNone)
  {
    if (detail)
    {
      *detail = why.str();
    }
    return error;
  }
  const cv::Mat view(static_cast<int>(raw.height), static_cast<int>(raw.width), channels == 3 ? CV_8UC3 : CV_8UC1,
                     const_cast<uint8_t*>(raw.data), raw.step);
  if (raw.encoding == "rgb8")
  {
    cv::cvtColor(view, image, cv::COLOR_RGB2BGR);
  }
  else
  {
    image = view;
  }
  if (detail)
  {
    detail->clear();
  }
  return InputError::kNone;
}

}  // namespace rotation_detector
