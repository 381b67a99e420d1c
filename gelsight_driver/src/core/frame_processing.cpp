#include "gelsight_driver/frame_processing.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace gelsight_driver
{
std::string validate(const PreprocessConfig& config)
{
  std::ostringstream error;
  if (!(config.crop >= 0.0 && config.crop <= 0.45))
  {
    error << "crop is " << config.crop << "; it must be a border fraction in [0, 0.45]";
  }
  else if (config.width < 0 || config.height < 0 || config.width > 16384 || config.height > 16384)
  {
    error << "width x height is " << config.width << " x " << config.height << "; each must be in [0, 16384]";
  }
  else if ((config.width == 0) != (config.height == 0))
  {
    error << "width x height is " << config.width << " x " << config.height
          << "; set both to 0 (keep the cropped size) or both > 0";
  }
  return error.str();
}

const char* toString(FrameError error)
{
  switch (error)
  {
    case FrameError::kNone:
      return "ok";
    case FrameError::kEmpty:
      return "empty frame";
    case FrameError::kBadDepth:
      return "not 8 bits per channel";
    case FrameError::kBadChannels:
      return "neither 1, 3 nor 4 channels";
    case FrameError::kTooSmall:
      return "frame too small for the crop";
  }
  return "unknown error";
}

bool isBlack(const cv::Mat& image, double level)
{
  if (level <= 0.0 || image.empty())
  {
    return false;
  }
  const cv::Scalar mean = cv::mean(image);
  double sum = 0.0;
  for (int c = 0; c < image.channels(); ++c)
  {
    sum += mean[c];
  }
  return sum / image.channels() < level;
}

bool SizeGuard::accept(const cv::Size& size, std::string& error)
{
  if (size_.empty())
  {
    size_ = size;
  }
  if (size == size_)
  {
    return true;
  }
  std::ostringstream text;
  text << "a " << size.width << "x" << size.height << " frame where the source's frames are " << size_.width << "x"
       << size_.height;
  error = text.str();
  return false;
}

FramePreprocessor::FramePreprocessor(const PreprocessConfig& config) : config_(config)
{
  const std::string error = validate(config);
  if (!error.empty())
  {
    throw std::invalid_argument(error);
  }
}

cv::Rect FramePreprocessor::cropRect(const cv::Size& input) const
{
  const int dx = static_cast<int>(std::lround(config_.crop * input.width));
  const int dy = static_cast<int>(std::lround(config_.crop * input.height));
  return cv::Rect(dx, dy, std::max(0, input.width - 2 * dx), std::max(0, input.height - 2 * dy));
}

cv::Size FramePreprocessor::outputSize(const cv::Size& input) const
{
  if (config_.width > 0)
  {
    return cv::Size(config_.width, config_.height);
  }
  return cropRect(input).size();
}

FrameError FramePreprocessor::process(const cv::Mat& raw, cv::Mat& out) const
{
  if (raw.empty())
  {
    return FrameError::kEmpty;
  }
  if (raw.depth() != CV_8U)
  {
    return FrameError::kBadDepth;
  }
  const int channels = raw.channels();
  if (channels != 1 && channels != 3 && channels != 4)
  {
    return FrameError::kBadChannels;
  }
  const cv::Rect roi = cropRect(raw.size());
  if (roi.width < 2 || roi.height < 2)
  {
    return FrameError::kTooSmall;
  }

  // A view, no copy; colour conversion (rare: the GelSight cameras deliver BGR) happens on the cropped part.
  cv::Mat cropped = raw(roi);
  cv::Mat bgr;
  if (channels == 1)
  {
    cv::cvtColor(cropped, bgr, cv::COLOR_GRAY2BGR);
  }
  else if (channels == 4)
  {
    cv::cvtColor(cropped, bgr, cv::COLOR_BGRA2BGR);
  }
  else
  {
    bgr = cropped;
  }

  const cv::Size size = outputSize(raw.size());
  if (out.size() != size || out.type() != CV_8UC3)
  {
    out.create(size, CV_8UC3);
  }
  if (bgr.size() == size)
  {
    bgr.copyTo(out);
  }
  else
  {
    // INTER_AREA when shrinking keeps the marker dots' darkness (no aliasing); linear when enlarging.
    const bool shrink = size.width < bgr.cols || size.height < bgr.rows;
    cv::resize(bgr, out, size, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  return FrameError::kNone;
}

}  // namespace gelsight_driver
