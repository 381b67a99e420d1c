#include "gelsight_driver/frame_source.h"

#include "gelsight_driver/image_decoding.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <opencv2/core/version.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace gelsight_driver
{
namespace
{
std::string trim(const std::string& s)
{
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos)
  {
    return "";
  }
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

bool isDirectory(const std::string& path)
{
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool startsWith(const std::string& s, const std::string& prefix)
{
  return s.compare(0, prefix.size(), prefix) == 0;
}

/// Explains why @p path cannot be opened, from the file system's point of view; empty if it looks fine.
std::string pathProblem(const std::string& path)
{
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
  {
    return std::strerror(errno);
  }
  if (S_ISDIR(st.st_mode))
  {
    return "it is a directory";
  }
  return "";
}

/// Camera, stream or video file through OpenCV's VideoCapture.
class CaptureSource : public FrameSource
{
public:
  CaptureSource(const SourceSpec& spec, const CaptureConfig& capture) : spec_(spec), capture_(capture) {}

  bool open(std::string& error) override
  {
    close();
    switch (spec_.kind)
    {
      case SourceKind::kDevice:
        return openDevice(error);
      case SourceKind::kStream:
        return openStream(error);
      default:
        return openFile(error);
    }
  }

  bool isOpen() const override { return capture_device_.isOpened(); }

  void close() override
  {
    if (capture_device_.isOpened())
    {
      capture_device_.release();
    }
    raw_jpeg_ = false;
    hold_back_ = false;
    ended_ = false;
    pending_.release();
    position_ = 0;
    delivered_ = 0;
  }

  ReadStatus read(cv::Mat& frame, std::string& error, std::chrono::steady_clock::time_point& grabbed) override
  {
    if (!hold_back_)
    {
      const ReadStatus status = readOne(frame, error, grabbed);
      delivered_ += status == ReadStatus::kFrame ? 1 : 0;
      return status;
    }
    // A codec the driver cannot check: a frame is handed out once the next one has been read (or the file ends
    // where its header says), since FFmpeg decodes the frame a truncated file ends in partly and says nothing.
    if (ended_)
    {
      return ReadStatus::kEnd;
    }
    if (pending_.empty())
    {
      const ReadStatus status = readOne(pending_, error, pending_grabbed_);
      if (status != ReadStatus::kFrame)
      {
        pending_.release();
        return status;
      }
    }
    cv::Mat next;
    std::chrono::steady_clock::time_point next_grabbed;
    const ReadStatus status = readOne(next, error, next_grabbed);
    if (status == ReadStatus::kBadFrame)
    {
      return status;
    }
    if (status == ReadStatus::kEndedEarly)
    {
      pending_.release();
      error += "; the frame it ends in may be incomplete and is dropped";
      return status;
    }
    frame = pending_;
    grabbed = pending_grabbed_;
    pending_ = next;
    pending_grabbed_ = next_grabbed;
    ended_ = status == ReadStatus::kEnd;
    ++delivered_;
    return ReadStatus::kFrame;
  }

  bool rewind(std::string& error) override
  {
    // Seeking to frame 0 is unreliable for some codecs; reopening is not.
    if (spec_.isLive())
    {
      error = "a live source cannot be rewound";
      return false;
    }
    if (!open(error))
    {
      error = spec_.location + ": " + error;
      return false;
    }
    return true;
  }

  double nativeFps() const override { return native_fps_; }
  int frameCount() const override { return frame_count_; }

private:
  /// One frame off the device or file, decoded; JPEG packets strictly. Tells a premature end from the end.
  ReadStatus readOne(cv::Mat& frame, std::string& error, std::chrono::steady_clock::time_point& grabbed)
  {
    if (!capture_device_.isOpened())
    {
      error = "not open";
      return spec_.isLive() ? ReadStatus::kFailed : ReadStatus::kEnd;
    }
    bool ok = false;
    cv::Mat data;
    try
    {
      // grab() takes the frame off the device, retrieve() decodes it: stamp in between.
      ok = capture_device_.grab();
      grabbed = std::chrono::steady_clock::now();
      ok = ok && capture_device_.retrieve(data);
    }
    catch (const cv::Exception& e)
    {
      error = e.what();
      if (spec_.isLive())
      {
        return ReadStatus::kFailed;
      }
      ok = false;
    }
    if (!ok || data.empty())
    {
      if (spec_.isLive())
      {
        error = "no frame (unplugged, stream ended or read timeout)";
        return ReadStatus::kFailed;
      }
      return endOfFile(error);
    }
    ++position_;
    if (raw_jpeg_ && data.rows == 1 && data.type() == CV_8UC1)
    {
      const std::string bad = decodeJpeg(data.ptr<unsigned char>(), data.total(), frame);
      if (!bad.empty())
      {
        error = "frame " + std::to_string(position_) + " of " + spec_.location + ": " + bad;
        return ReadStatus::kBadFrame;
      }
      return ReadStatus::kFrame;
    }
    frame = data;
    return ReadStatus::kFrame;
  }

  /// The file gave no more frames: its end, or (before the count its header announces) a premature end.
  ReadStatus endOfFile(std::string& error)
  {
    const std::string problem = pathProblem(spec_.location);
    if (frame_count_ > 0 && position_ < frame_count_)
    {
      error = spec_.location + ": read " + std::to_string(delivered_) + " of the " + std::to_string(frame_count_) +
              " frames its header announces; the file ends early (" +
              (problem.empty() ? "truncated, or still being written?" : "it is gone: " + problem) + ")";
      return ReadStatus::kEndedEarly;
    }
    return ReadStatus::kEnd;
  }

  /// MJPEG in a file or a stream, or an MJPG camera: ask for the compressed frames and decode them here, strictly.
  void useRawJpeg(bool device)
  {
    const int fourcc = static_cast<int>(capture_device_.get(cv::CAP_PROP_FOURCC));
    std::string tag;
    for (int i = 0; i < 4; ++i)
    {
      tag += static_cast<char>(std::toupper((fourcc >> (8 * i)) & 0xFF));
    }
    if (tag != "MJPG" && tag != "MJPE" && tag != "JPEG" && tag != "AVDJ")
    {
      return;
    }
    // FFmpeg hands out the packets with CAP_PROP_FORMAT -1, V4L2 the buffers without conversion to BGR.
    raw_jpeg_ =
        device ? capture_device_.set(cv::CAP_PROP_CONVERT_RGB, 0) : capture_device_.set(cv::CAP_PROP_FORMAT, -1);
  }

  bool openDevice(std::string& error)
  {
    if (spec_.index < 0)
    {
      const std::string problem = pathProblem(spec_.location);
      if (!problem.empty())
      {
        error = problem;
        return false;
      }
    }
    const bool opened = spec_.index >= 0 ? capture_device_.open(spec_.index, cv::CAP_V4L2)
                                         : capture_device_.open(spec_.location, cv::CAP_V4L2);
    if (!opened)
    {
      error = "V4L2 could not open it (busy, not a capture device, or no permission: is the user in group video?)";
      return false;
    }
    if (capture_.fourcc.size() == 4)
    {
      const auto& f = capture_.fourcc;
      capture_device_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]));
    }
    if (capture_.width > 0 && capture_.height > 0)
    {
      capture_device_.set(cv::CAP_PROP_FRAME_WIDTH, capture_.width);
      capture_device_.set(cv::CAP_PROP_FRAME_HEIGHT, capture_.height);
    }
    if (capture_.fps > 0)
    {
      capture_device_.set(cv::CAP_PROP_FPS, capture_.fps);
    }
    // Latency over smoothness: keep one buffer so a slow consumer gets the newest frame, not an old one.
    capture_device_.set(cv::CAP_PROP_BUFFERSIZE, 1);
    useRawJpeg(true);
    return true;
  }

  bool openStream(std::string& error)
  {
    bool opened = false;
    try
    {
#if CV_VERSION_MAJOR > 4 || \
    (CV_VERSION_MAJOR == 4 && (CV_VERSION_MINOR > 5 || (CV_VERSION_MINOR == 5 && CV_VERSION_REVISION >= 2)))
      const std::vector<int> params = { cv::CAP_PROP_OPEN_TIMEOUT_MSEC, static_cast<int>(capture_.open_timeout * 1000),
                                        cv::CAP_PROP_READ_TIMEOUT_MSEC,
                                        static_cast<int>(capture_.read_timeout * 1000) };
      opened = capture_device_.open(spec_.location, cv::CAP_FFMPEG, params);
#else
      // OpenCV before 4.5.2 (Ubuntu 20.04 has 4.2) takes no open parameters: FFmpeg's own timeouts apply.
      opened = capture_device_.open(spec_.location, cv::CAP_FFMPEG);
#endif
    }
    catch (const cv::Exception& e)
    {
      error = e.what();
      return false;
    }
    if (!opened)
    {
      error = "no stream answers at that URL (server down, wrong URL, or not MJPEG/RTSP)";
      return false;
    }
    useRawJpeg(false);
    return true;
  }

  bool openFile(std::string& error)
  {
    const std::string problem = pathProblem(spec_.location);
    if (!problem.empty())
    {
      error = problem;
      return false;
    }
    bool opened = false;
    try
    {
      opened = capture_device_.open(spec_.location, cv::CAP_FFMPEG);
    }
    catch (const cv::Exception& e)
    {
      error = e.what();
      return false;
    }
    if (!opened)
    {
      error = "not a video OpenCV can decode";
      return false;
    }
    const double fps = capture_device_.get(cv::CAP_PROP_FPS);
    native_fps_ = (fps >= 1.0 && fps <= 1000.0) ? fps : 0.0;
    const double count = capture_device_.get(cv::CAP_PROP_FRAME_COUNT);
    frame_count_ = count > 0 ? static_cast<int>(count) : 0;
    useRawJpeg(false);
    hold_back_ = !raw_jpeg_;
    return true;
  }

  SourceSpec spec_;
  CaptureConfig capture_;
  cv::VideoCapture capture_device_;
  double native_fps_ = 0.0;
  int frame_count_ = 0;
  bool raw_jpeg_ = false;   // frames arrive as JPEG data and are decoded by decodeJpeg()
  bool hold_back_ = false;  // a file of another codec: one frame is read ahead (see read())
  bool ended_ = false;      // hold_back_: the file ended where its header said, after pending_
  cv::Mat pending_;         // hold_back_: the frame read ahead
  std::chrono::steady_clock::time_point pending_grabbed_;
  int position_ = 0;   // frames the file or device gave since open()
  int delivered_ = 0;  // of them, handed out whole by read()
};

/// A folder of images, replayed in natural name order.
class FolderSource : public FrameSource
{
public:
  explicit FolderSource(const SourceSpec& spec) : spec_(spec) {}

  bool open(std::string& error) override
  {
    files_ = listImages(spec_.location);
    next_ = 0;
    open_ = !files_.empty();
    if (!open_)
    {
      const std::string problem = pathProblem(spec_.location);
      error = isDirectory(spec_.location) ? "the folder holds no image files (png, jpg, bmp, tif, ppm, pgm, webp)"
                                          : "cannot read the folder" + (problem.empty() ? "" : ": " + problem);
    }
    return open_;
  }

  bool isOpen() const override { return open_; }
  void close() override { open_ = false; }

  ReadStatus read(cv::Mat& frame, std::string& error, std::chrono::steady_clock::time_point& grabbed) override
  {
    grabbed = std::chrono::steady_clock::now();
    if (!open_ || next_ >= files_.size())
    {
      return ReadStatus::kEnd;
    }
    const std::string& file = files_[next_++];
    const std::string problem = pathProblem(file);
    if (!problem.empty())
    {
      error = file + " has vanished from the folder (" + problem + ")";
      return ReadStatus::kBadFrame;
    }
    error = readImageFile(file, frame);
    return error.empty() ? ReadStatus::kFrame : ReadStatus::kBadFrame;
  }

  bool rewind(std::string& error) override
  {
    // List the folder again: files may have come or gone, or the folder itself.
    if (!open(error))
    {
      error = spec_.location + ": " + error;
      return false;
    }
    return true;
  }

  double nativeFps() const override { return 0.0; }
  int frameCount() const override { return static_cast<int>(files_.size()); }

private:
  SourceSpec spec_;
  std::vector<std::string> files_;
  size_t next_ = 0;
  bool open_ = false;
};

}  // namespace

const char* toString(SourceKind kind)
{
  switch (kind)
  {
    case SourceKind::kDevice:
      return "camera";
    case SourceKind::kStream:
      return "stream";
    case SourceKind::kFile:
      return "video file";
    case SourceKind::kFolder:
      return "image folder";
  }
  return "source";
}

SourceSpec parseSource(const std::string& source)
{
  SourceSpec spec;
  spec.location = trim(source);
  if (spec.location.empty())
  {
    throw std::invalid_argument(
        "the source is empty; give a device (/dev/video0 or 0), a stream URL, a video file "
        "or an image folder");
  }
  const std::string& s = spec.location;
  if (std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }) && s.size() <= 4)
  {
    spec.kind = SourceKind::kDevice;
    spec.index = std::stoi(s);
  }
  else if (startsWith(s, "/dev/"))
  {
    spec.kind = SourceKind::kDevice;
  }
  else if (s.find("://") != std::string::npos && !startsWith(s, "file://"))
  {
    spec.kind = SourceKind::kStream;
  }
  else
  {
    if (startsWith(s, "file://"))
    {
      spec.location = s.substr(7);
    }
    spec.kind = isDirectory(spec.location) ? SourceKind::kFolder : SourceKind::kFile;
  }
  return spec;
}

std::unique_ptr<FrameSource> makeSource(const SourceSpec& spec, const CaptureConfig& capture)
{
  if (spec.kind == SourceKind::kFolder)
  {
    return std::make_unique<FolderSource>(spec);
  }
  return std::make_unique<CaptureSource>(spec, capture);
}

bool naturalLess(const std::string& a, const std::string& b)
{
  size_t i = 0;
  size_t j = 0;
  while (i < a.size() && j < b.size())
  {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j])))
    {
      size_t i_end = i;
      size_t j_end = j;
      while (i_end < a.size() && std::isdigit(static_cast<unsigned char>(a[i_end])))
        ++i_end;
      while (j_end < b.size() && std::isdigit(static_cast<unsigned char>(b[j_end])))
        ++j_end;
      // Compare the digit runs by value: strip leading zeros, then the longer run is larger.
      size_t i_nz = i;
      size_t j_nz = j;
      while (i_nz + 1 < i_end && a[i_nz] == '0')
        ++i_nz;
      while (j_nz + 1 < j_end && b[j_nz] == '0')
        ++j_nz;
      const size_t len_a = i_end - i_nz;
      const size_t len_b = j_end - j_nz;
      if (len_a != len_b)
      {
        return len_a < len_b;
      }
      const int cmp = a.compare(i_nz, len_a, b, j_nz, len_b);
      if (cmp != 0)
      {
        return cmp < 0;
      }
      i = i_end;
      j = j_end;
    }
    else
    {
      if (a[i] != b[j])
      {
        return a[i] < b[j];
      }
      ++i;
      ++j;
    }
  }
  return (a.size() - i) < (b.size() - j);
}

std::vector<std::string> listImages(const std::string& folder)
{
  std::vector<std::string> files;
  cv::String pattern = folder + "/*";
  std::vector<cv::String> entries;
  try
  {
    cv::glob(pattern, entries, false);
  }
  catch (const cv::Exception&)
  {
    return files;
  }
  static const std::vector<std::string> kExtensions = { ".png",  ".jpg", ".jpeg", ".bmp", ".tif",
                                                        ".tiff", ".ppm", ".pgm",  ".pnm", ".webp" };
  for (const auto& entry : entries)
  {
    std::string lower = entry;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    const auto dot = lower.rfind('.');
    if (dot == std::string::npos || isDirectory(entry))
    {
      continue;
    }
    if (std::find(kExtensions.begin(), kExtensions.end(), lower.substr(dot)) != kExtensions.end())
    {
      files.push_back(entry);
    }
  }
  std::sort(files.begin(), files.end(), naturalLess);
  return files;
}

Backoff::Backoff(double min_seconds, double max_seconds) : min_(min_seconds), max_(max_seconds), current_(min_seconds)
{
  if (!(min_seconds > 0.0 && min_seconds <= max_seconds))
  {
    throw std::invalid_argument("reconnect delays must satisfy 0 < retry_min <= retry_max");
  }
}

double Backoff::next()
{
  const double wait = current_;
  current_ = std::min(max_, current_ * 2.0);
  return wait;
}

}  // namespace gelsight_driver
