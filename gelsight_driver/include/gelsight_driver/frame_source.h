/**
 * @file frame_source.h
 * @brief Where GelSight frames come from: a V4L2 camera, an MJPEG/HTTP stream, a video file or a folder of
 *        images. No ROS in here.
 */
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace gelsight_driver
{
/// The kind of a `~source` string.
enum class SourceKind
{
  kDevice,  ///< V4L2 device: "/dev/video0", "/dev/v4l/by-id/...", or an index such as "0"
  kStream,  ///< network stream opened by URL: "http://host:8080/?action=stream", "rtsp://..."
  kFile,    ///< a video file (anything that is not one of the others)
  kFolder,  ///< an existing directory of image files, replayed in natural name order
};

const char* toString(SourceKind kind);

/// A parsed `~source`.
struct SourceSpec
{
  SourceKind kind = SourceKind::kFile;
  std::string location;  ///< as given, without surrounding whitespace
  int index = -1;        ///< the camera index when the source is a bare number

  /// Live sources are retried when they fail; replayed ones (files, folders) are fatal when they fail.
  bool isLive() const { return kind == SourceKind::kDevice || kind == SourceKind::kStream; }
};

/// @throws std::invalid_argument when @p source is empty or blank.
SourceSpec parseSource(const std::string& source);

/// How a live camera is asked to capture (the GelSight Mini only offers MJPG 3280x2464 at 25 fps).
struct CaptureConfig
{
  std::string fourcc = "MJPG";  ///< pixel format requested from a V4L2 device; empty = the device's default
  int width = 3280;             ///< capture size requested from a V4L2 device; 0 = the device's default
  int height = 2464;
  double fps = 25.0;          ///< rate requested from a V4L2 device; 0 = the device's default
  double open_timeout = 5.0;  ///< s, for streams
  double read_timeout = 2.0;  ///< s, for streams: a silent stream counts as failed after this
};

/// Outcome of FrameSource::read().
enum class ReadStatus
{
  kFrame,       ///< a decoded frame
  kBadFrame,    ///< this item did not decode whole (a corrupt or truncated image or video frame); the next may be fine
  kEnd,         ///< a replayed source has no more frames
  kEndedEarly,  ///< a replayed source ended before the frames it announced (a truncated video): the pass is over
  kFailed,      ///< the device or stream stopped delivering; close and reopen it
};

/**
 * A source of raw frames. Not thread-safe: one thread opens, reads and closes it.
 */
class FrameSource
{
public:
  virtual ~FrameSource() = default;

  /// Opens the source; on failure returns false and says why in @p error.
  virtual bool open(std::string& error) = 0;
  virtual bool isOpen() const = 0;
  virtual void close() = 0;

  /**
   * Reads the next frame into @p frame; on kBadFrame, kEndedEarly and kFailed, @p error says what happened and
   * names the file. Only a frame that decoded whole is returned as kFrame: JPEG data (image files, MJPEG videos
   * and streams, MJPG cameras) is decoded strictly (decodeJpeg()); from a video of another codec, the frame a
   * truncated file ends in is held back and dropped. @p grabbed is when the frame was taken off the device,
   * before decoding (for capture time stamps). A frame is memory of its own (the decoders copy out of their
   * buffers): it stays valid after the next read(), and the source keeps no view of it.
   */
  virtual ReadStatus read(cv::Mat& frame, std::string& error, std::chrono::steady_clock::time_point& grabbed) = 0;

  /// Starts a replayed source again from its first frame (for `~loop`), reopening a file and listing a folder
  /// again; false (with the reason in @p error, naming the path) when it has gone, and for live sources.
  virtual bool rewind(std::string& error) = 0;

  /// The source's own frame rate where it knows one (a video container's), else 0.
  virtual double nativeFps() const = 0;

  /// Number of frames of a replayed source where known, else 0.
  virtual int frameCount() const = 0;
};

/// Makes the source for @p spec. Nothing is opened yet.
std::unique_ptr<FrameSource> makeSource(const SourceSpec& spec, const CaptureConfig& capture);

/// The image files of @p folder (by extension: png, jpg, jpeg, bmp, tif, tiff, ppm, pgm, pnm, webp) in
/// natural order ("f2.png" before "f10.png"). Empty when there are none or the folder cannot be read.
std::vector<std::string> listImages(const std::string& folder);

/// True when @p a sorts before @p b in natural order: runs of digits compare by value.
bool naturalLess(const std::string& a, const std::string& b);

/**
 * Exponential backoff for reconnecting: min, 2 min, 4 min, ... capped at max.
 */
class Backoff
{
public:
  /// @throws std::invalid_argument unless 0 < min <= max.
  Backoff(double min_seconds, double max_seconds);
  /// The next wait in seconds, then doubles it.
  double next();
  void reset() { current_ = min_; }

private:
  double min_;
  double max_;
  double current_;
};

}  // namespace gelsight_driver
