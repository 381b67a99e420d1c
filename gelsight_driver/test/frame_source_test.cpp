// Source parsing, replay of video files and image folders, natural order and reconnect backoff.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>
#include <stdexcept>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "gelsight_driver/frame_source.h"

using gelsight_driver::ReadStatus;
using gelsight_driver::SourceKind;

namespace
{
/// A fresh temporary directory, removed with its files at the end of the test.
class TempDir
{
public:
  TempDir()
  {
    char pattern[] = "/tmp/gelsight_driver_test_XXXXXX";
    path_ = ::mkdtemp(pattern);
  }
  ~TempDir() { std::system(("rm -rf '" + path_ + "'").c_str()); }
  const std::string& path() const { return path_; }

private:
  std::string path_;
};

int drain(gelsight_driver::FrameSource& source, int* bad = nullptr)
{
  int frames = 0;
  cv::Mat frame;
  std::string error;
  std::chrono::steady_clock::time_point grabbed;
  for (int i = 0; i < 10000; ++i)
  {
    const ReadStatus status = source.read(frame, error, grabbed);
    if (status == ReadStatus::kEnd || status == ReadStatus::kFailed)
    {
      break;
    }
    if (status == ReadStatus::kFrame)
    {
      EXPECT_FALSE(frame.empty());
      ++frames;
    }
    else if (bad)
    {
      ++*bad;
    }
  }
  return frames;
}

/// A textured frame (noise on a gradient, a number): any missing part of it shows.
cv::Mat texturedFrame(int index, int width = 160, int height = 120)
{
  cv::Mat frame(height, width, CV_8UC3);
  cv::RNG rng(1000 + index);
  rng.fill(frame, cv::RNG::UNIFORM, cv::Scalar::all(40), cv::Scalar::all(220));
  return frame;
}

std::vector<unsigned char> readBytes(const std::string& path)
{
  std::ifstream file(path, std::ios::binary);
  return std::vector<unsigned char>((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& path, const std::vector<unsigned char>& bytes, size_t count)
{
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), count);
}

/// Every frame @p source yields, and how its replay ended.
std::vector<cv::Mat> readAll(gelsight_driver::FrameSource& source, ReadStatus* last = nullptr, int* bad = nullptr)
{
  std::vector<cv::Mat> frames;
  cv::Mat frame;
  std::string error;
  std::chrono::steady_clock::time_point grabbed;
  for (int i = 0; i < 10000; ++i)
  {
    const ReadStatus status = source.read(frame, error, grabbed);
    if (status == ReadStatus::kFrame)
    {
      frames.push_back(frame.clone());
      continue;
    }
    if (status == ReadStatus::kBadFrame)
    {
      if (bad)
      {
        ++*bad;
      }
      continue;
    }
    if (last)
    {
      *last = status;
    }
    break;
  }
  return frames;
}

/// Writes @p frames frames of texturedFrame() as a video with @p fourcc; false when OpenCV has no such encoder.
bool writeVideo(const std::string& file, const char* fourcc, int frames)
{
  cv::VideoWriter writer(file, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), 25.0,
                         cv::Size(160, 120));
  if (!writer.isOpened())
  {
    return false;
  }
  for (int i = 0; i < frames; ++i)
  {
    writer.write(texturedFrame(i));
  }
  return true;
}

/// Replays @p file cut to @p fraction of its size: every frame must be one of the whole file's, in order.
void expectOnlyWholeFramesFromTruncatedVideo(const std::string& file, double fraction)
{
  auto whole = gelsight_driver::makeSource(gelsight_driver::parseSource(file), {});
  std::string error;
  ASSERT_TRUE(whole->open(error)) << error;
  const std::vector<cv::Mat> reference = readAll(*whole);
  ASSERT_EQ(reference.size(), 30u);

  const std::string cut = file + ".cut.avi";
  const auto bytes = readBytes(file);
  writeBytes(cut, bytes, static_cast<size_t>(bytes.size() * fraction));
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(cut), {});
  ASSERT_TRUE(source->open(error)) << error;
  EXPECT_EQ(source->frameCount(), 30);
  ReadStatus last = ReadStatus::kFrame;
  const std::vector<cv::Mat> frames = readAll(*source, &last);
  EXPECT_GT(frames.size(), 5u);
  EXPECT_LT(frames.size(), 30u);
  for (size_t i = 0; i < frames.size(); ++i)
  {
    ASSERT_EQ(frames[i].size(), reference[i].size());
    EXPECT_EQ(cv::norm(frames[i], reference[i], cv::NORM_INF), 0.0)
        << "frame " << i << " of " << frames.size() << " is not whole";
  }
  // The early end is not the normal end of a replay.
  EXPECT_NE(last, ReadStatus::kEnd);
}
}  // namespace

TEST(ParseSource, Devices)
{
  auto s = gelsight_driver::parseSource("/dev/video0");
  EXPECT_EQ(s.kind, SourceKind::kDevice);
  EXPECT_EQ(s.index, -1);
  EXPECT_TRUE(s.isLive());
  s = gelsight_driver::parseSource(" 2 ");
  EXPECT_EQ(s.kind, SourceKind::kDevice);
  EXPECT_EQ(s.index, 2);
  s = gelsight_driver::parseSource("/dev/v4l/by-id/usb-GelSight_GelSight_Mini_R0B_2BGV-video-index0");
  EXPECT_EQ(s.kind, SourceKind::kDevice);
}

TEST(ParseSource, StreamsFilesAndFolders)
{
  EXPECT_EQ(gelsight_driver::parseSource("http://10.0.0.2:8080/?action=stream").kind, SourceKind::kStream);
  EXPECT_EQ(gelsight_driver::parseSource("rtsp://cam/stream").kind, SourceKind::kStream);
  EXPECT_EQ(gelsight_driver::parseSource("/data/grasp.avi").kind, SourceKind::kFile);
  EXPECT_FALSE(gelsight_driver::parseSource("/data/grasp.avi").isLive());
  TempDir dir;
  EXPECT_EQ(gelsight_driver::parseSource(dir.path()).kind, SourceKind::kFolder);
  auto s = gelsight_driver::parseSource("file://" + dir.path());
  EXPECT_EQ(s.kind, SourceKind::kFolder);
  EXPECT_EQ(s.location, dir.path());
  EXPECT_THROW(gelsight_driver::parseSource("  "), std::invalid_argument);
}

TEST(NaturalOrder, DigitRunsCompareByValue)
{
  EXPECT_TRUE(gelsight_driver::naturalLess("frame_2.png", "frame_10.png"));
  EXPECT_FALSE(gelsight_driver::naturalLess("frame_10.png", "frame_2.png"));
  EXPECT_TRUE(gelsight_driver::naturalLess("a.png", "b.png"));
  EXPECT_TRUE(gelsight_driver::naturalLess("f007.png", "f08.png"));
  EXPECT_TRUE(gelsight_driver::naturalLess("f1", "f1a"));
  EXPECT_FALSE(gelsight_driver::naturalLess("same", "same"));
}

TEST(VideoFile, ReplaysEveryFrameAndRewinds)
{
  TempDir dir;
  const std::string file = dir.path() + "/clip.avi";
  {
    cv::VideoWriter writer(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 12; ++i)
    {
      writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(i * 10, 0, 0)));
    }
  }
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(file), {});
  std::string error;
  ASSERT_TRUE(source->open(error)) << error;
  EXPECT_DOUBLE_EQ(source->nativeFps(), 25.0);
  EXPECT_EQ(source->frameCount(), 12);
  EXPECT_EQ(drain(*source), 12);
  ASSERT_TRUE(source->rewind(error)) << error;
  EXPECT_EQ(drain(*source), 12);
}

// Issue 12 audit: a frame read is the caller's own memory, not a view of the decoder's buffer that the next read
// overwrites (the nodelet publishes from it while the capture goes on).
TEST(VideoFile, AFrameStaysValidAfterTheNextRead)
{
  TempDir dir;
  const std::string file = dir.path() + "/clip.avi";
  {
    cv::VideoWriter writer(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 3; ++i)
    {
      writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 + i * 80, 0, 0)));
    }
  }
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(file), {});
  std::string error;
  ASSERT_TRUE(source->open(error)) << error;
  std::chrono::steady_clock::time_point grabbed;
  cv::Mat first, second;
  ASSERT_EQ(source->read(first, error, grabbed), ReadStatus::kFrame);
  const cv::Mat copy = first.clone();
  ASSERT_EQ(source->read(second, error, grabbed), ReadStatus::kFrame);
  EXPECT_NE(first.data, second.data);
  EXPECT_EQ(cv::norm(first, copy, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(first, second, cv::NORM_INF), 40.0);
}

TEST(VideoFile, MissingAndCorruptFilesFailToOpenWithAReason)
{
  TempDir dir;
  std::string error;
  auto missing = gelsight_driver::makeSource(gelsight_driver::parseSource(dir.path() + "/nope.avi"), {});
  EXPECT_FALSE(missing->open(error));
  EXPECT_NE(error.find("No such file"), std::string::npos) << error;

  const std::string junk = dir.path() + "/junk.avi";
  std::ofstream(junk) << "this is not a video, just some bytes that look nothing like RIFF";
  auto corrupt = gelsight_driver::makeSource(gelsight_driver::parseSource(junk), {});
  // Either OpenCV refuses it at once, or it opens and yields no frame; it never yields an image.
  if (corrupt->open(error))
  {
    EXPECT_EQ(drain(*corrupt), 0);
  }
  else
  {
    EXPECT_FALSE(error.empty());
  }
}

TEST(ImageFolder, NaturalOrderSkipsOtherFilesAndReportsCorruptImages)
{
  TempDir dir;
  for (int i : { 10, 2, 1 })
  {
    cv::imwrite(dir.path() + "/f" + std::to_string(i) + ".png", cv::Mat(8, 8, CV_8UC3, cv::Scalar(i, i, i)));
  }
  std::ofstream(dir.path() + "/notes.txt") << "not an image";
  std::ofstream(dir.path() + "/f5.png") << "broken png";
  const auto files = gelsight_driver::listImages(dir.path());
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(files[0], dir.path() + "/f1.png");
  EXPECT_EQ(files[1], dir.path() + "/f2.png");
  EXPECT_EQ(files[2], dir.path() + "/f5.png");
  EXPECT_EQ(files[3], dir.path() + "/f10.png");

  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(dir.path()), {});
  std::string error;
  ASSERT_TRUE(source->open(error)) << error;
  int bad = 0;
  EXPECT_EQ(drain(*source, &bad), 3);
  EXPECT_EQ(bad, 1);
}

TEST(ImageFolder, TruncatedJpegIsNotAFrame)
{
  // Bug: cv::imread pads a truncated JPEG with grey and only warns; the driver published it.
  TempDir dir;
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", texturedFrame(1), jpeg);
  cv::imwrite(dir.path() + "/f1.jpg", texturedFrame(1));
  writeBytes(dir.path() + "/f2.jpg", jpeg, jpeg.size() / 2);
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(dir.path()), {});
  std::string error;
  ASSERT_TRUE(source->open(error)) << error;
  int bad = 0;
  const auto frames = readAll(*source, nullptr, &bad);
  EXPECT_EQ(frames.size(), 1u);
  EXPECT_EQ(bad, 1);
}

TEST(ImageFolder, CutJpegWithEndMarkerAppendedIsNotAFrame)
{
  // A structural check is fooled: the file ends in FF D9 as a whole JPEG does, but half the scan is missing.
  TempDir dir;
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", texturedFrame(2), jpeg);
  std::vector<unsigned char> cut(jpeg.begin(), jpeg.begin() + jpeg.size() / 2);
  cut.push_back(0xFF);
  cut.push_back(0xD9);
  writeBytes(dir.path() + "/f1.jpg", cut, cut.size());
  cv::imwrite(dir.path() + "/f2.jpg", texturedFrame(3));
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(dir.path()), {});
  std::string error;
  ASSERT_TRUE(source->open(error)) << error;
  int bad = 0;
  const auto frames = readAll(*source, nullptr, &bad);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(bad, 1);
  EXPECT_EQ(cv::norm(frames[0], cv::imread(dir.path() + "/f2.jpg"), cv::NORM_INF), 0.0);
}

TEST(VideoFile, TruncatedMjpegVideoYieldsOnlyWholeFrames)
{
  // Bug: FFmpeg decodes the cut last frame of a truncated MJPG AVI partly, and the replay ended as if complete.
  TempDir dir;
  const std::string file = dir.path() + "/mjpg.avi";
  ASSERT_TRUE(writeVideo(file, "MJPG", 30));
  expectOnlyWholeFramesFromTruncatedVideo(file, 0.55);
}

TEST(VideoFile, TruncatedFfv1VideoYieldsOnlyWholeFrames)
{
  // Another codec, which the driver cannot check frame by frame: the frame the file ends in is held back.
  TempDir dir;
  const std::string file = dir.path() + "/ffv1.avi";
  if (!writeVideo(file, "FFV1", 30))
  {
    GTEST_SKIP() << "this OpenCV cannot write FFV1";
  }
  expectOnlyWholeFramesFromTruncatedVideo(file, 0.55);
}

TEST(ImageFolder, EmptyFolderFailsToOpen)
{
  TempDir dir;
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource(dir.path()), {});
  std::string error;
  EXPECT_FALSE(source->open(error));
  EXPECT_NE(error.find("no image files"), std::string::npos) << error;
}

TEST(Device, MissingDeviceFailsToOpenAndNamesTheReason)
{
  auto source = gelsight_driver::makeSource(gelsight_driver::parseSource("/dev/video_does_not_exist"), {});
  std::string error;
  EXPECT_FALSE(source->open(error));
  EXPECT_NE(error.find("No such file"), std::string::npos) << error;
  cv::Mat frame;
  std::chrono::steady_clock::time_point grabbed;
  EXPECT_EQ(source->read(frame, error, grabbed), ReadStatus::kFailed);
  EXPECT_FALSE(source->rewind(error));
}

TEST(Backoff, DoublesUpToTheCapAndResets)
{
  gelsight_driver::Backoff backoff(0.5, 3.0);
  EXPECT_DOUBLE_EQ(backoff.next(), 0.5);
  EXPECT_DOUBLE_EQ(backoff.next(), 1.0);
  EXPECT_DOUBLE_EQ(backoff.next(), 2.0);
  EXPECT_DOUBLE_EQ(backoff.next(), 3.0);
  EXPECT_DOUBLE_EQ(backoff.next(), 3.0);
  backoff.reset();
  EXPECT_DOUBLE_EQ(backoff.next(), 0.5);
  EXPECT_THROW(gelsight_driver::Backoff(0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(gelsight_driver::Backoff(2.0, 1.0), std::invalid_argument);
}
