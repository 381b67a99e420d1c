/**
 * @file frame_processing.h
 * @brief Turns a raw GelSight camera frame into the published image: colour conversion to BGR, border crop,
 *        resize. No ROS in here.
 */
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace gelsight_driver
{
/// How a raw frame becomes the published one.
struct PreprocessConfig
{
  /// Fraction of the width (and of the height) cut from each border, in [0, 0.45]. The GelSight Mini's
  /// usual pipeline cuts 15% to keep only the gel.
  double crop = 0.15;
  /// Output size in pixels; 0 for both keeps the cropped size. Either both are 0 or both are > 0.
  int width = 320;
  int height = 240;
};

/// Empty when @p config is usable, otherwise a sentence naming the bad field and the valid range.
std::string validate(const PreprocessConfig& config);

/// Why a raw frame cannot be published.
enum class FrameError
{
  kNone,         ///< converted
  kEmpty,        ///< no pixels
  kBadDepth,     ///< not 8 bits per channel
  kBadChannels,  ///< neither 1, 3 nor 4 channels
  kTooSmall,     ///< the crop leaves less than 2x2 pixels
};

/// True when the mean of @p image over all pixels and channels is below @p level (sensor LEDs off, lens covered,
/// a camera's blank start-up frames). Never true for @p level <= 0 (the check disabled) or an empty image.
bool isBlack(const cv::Mat& image, double level);

/**
 * One source, one frame size: the first frame after reset() sets it, and a frame of another size (a stray image
 * in a folder, a camera that changed mode) is refused, so that what is published does not change shape.
 */
class SizeGuard
{
public:
  /// Forgets the size (the source was reopened).
  void reset() { size_ = cv::Size(); }
  /// True when @p size is the source's; otherwise false and @p error says both sizes.
  bool accept(const cv::Size& size, std::string& error);

private:
  cv::Size size_;
};

/// A short English description of @p error.
const char* toString(FrameError error);

/**
 * Crop and resize of raw frames. Stateless after construction; safe to call from several threads. It keeps no view
 * of a caller's image past a call (neither of `raw` nor of `out`): buffers may be freed as soon as process() returns.
 */
class FramePreprocessor
{
public:
  /// @throws std::invalid_argument with validate()'s message when @p config is not usable.
  explicit FramePreprocessor(const PreprocessConfig& config);

  const PreprocessConfig& config() const { return config_; }

  /// The region of a frame of size @p input that survives the crop (centred, rounded to whole pixels).
  cv::Rect cropRect(const cv::Size& input) const;

  /// Size of the output for an input of size @p input.
  cv::Size outputSize(const cv::Size& input) const;

  /**
   * Converts @p raw (8-bit gray, BGR or BGRA) to a BGR image of outputSize(raw.size()).
   *
   * When @p out already has that size and type CV_8UC3 its buffer is written in place (so it may wrap the
   * data of an outgoing message); otherwise it is reallocated. On error @p out is left untouched.
   */
  FrameError process(const cv::Mat& raw, cv::Mat& out) const;

private:
  PreprocessConfig config_;
};

}  // namespace gelsight_driver
