// Source parsing, replay of video files and image folders, natural order and reconnect backoff.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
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
  ASSERT_TRUE(source->rewind());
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
  EXPECT_FALSE(source->rewind());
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
