// Raw buffers as the nodelet gets them (wrapImage) and a mixed stream of encodings, sizes and corrupt frames through
// wrapImage + RotationDetector::process, each buffer freed right after its call as a ROS message is. Under
// make sanitize (AddressSanitizer + UBSan) this is the replay of bad input through the core.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "rotation_detector/detector.h"
#include "rotation_detector/input.h"
#include "synthetic_gel.h"

using namespace rotation_detector;
using namespace rotation_detector::test;

namespace
{
/// A message-like buffer: @p image's pixels in @p encoding with @p pad bytes after each row.
std::vector<uint8_t> toBuffer(const cv::Mat& bgr, const std::string& encoding, int pad, uint32_t& step)
{
  cv::Mat px;
  if (encoding == "mono8")
    cv::cvtColor(bgr, px, cv::COLOR_BGR2GRAY);
  else if (encoding == "rgb8")
    cv::cvtColor(bgr, px, cv::COLOR_BGR2RGB);
  else if (encoding == "bgra8")
    cv::cvtColor(bgr, px, cv::COLOR_BGR2BGRA);
  else
    px = bgr;
  step = static_cast<uint32_t>(px.cols * px.elemSize() + pad);
  std::vector<uint8_t> out(static_cast<size_t>(step) * px.rows, 0);
  for (int y = 0; y < px.rows; ++y)
    std::memcpy(out.data() + static_cast<size_t>(y) * step, px.ptr(y), px.cols * px.elemSize());
  return out;
}

RawImage describe(const std::vector<uint8_t>& buffer, const std::string& encoding, int w, int h, uint32_t step)
{
  RawImage raw;
  raw.encoding = encoding;
  raw.width = w;
  raw.height = h;
  raw.step = step;
  raw.data = buffer.data();
  raw.size = buffer.size();
  return raw;
}
}  // namespace

TEST(Input, BuffersAreCheckedAgainstTheirEncodingSizeAndStep)
{
  Gel gel;
  const cv::Mat bgr = gel.frame(false);
  uint32_t step = 0;
  std::vector<uint8_t> buffer = toBuffer(bgr, "bgr8", 4, step);
  cv::Mat image;
  std::string detail;
  ASSERT_EQ(wrapImage(describe(buffer, "bgr8", 320, 240, step), image, &detail), InputError::kNone) << detail;
  EXPECT_EQ(image.data, buffer.data()) << "bgr8 is wrapped, not copied";
  EXPECT_EQ(cv::norm(image, bgr, cv::NORM_INF), 0.0);

  std::vector<uint8_t> rgb = toBuffer(bgr, "rgb8", 0, step);
  ASSERT_EQ(wrapImage(describe(rgb, "rgb8", 320, 240, step), image), InputError::kNone);
  EXPECT_EQ(cv::norm(image, bgr, cv::NORM_INF), 0.0) << "rgb8 comes out as BGR";

  std::vector<uint8_t> mono = toBuffer(bgr, "mono8", 0, step);
  ASSERT_EQ(wrapImage(describe(mono, "mono8", 320, 240, step), image), InputError::kNone);
  EXPECT_EQ(image.type(), CV_8UC1);

  EXPECT_EQ(wrapImage(describe(buffer, "bgra8", 320, 240, step), image, &detail), InputError::kBadEncoding);
  EXPECT_NE(detail.find("bgra8"), std::string::npos);
  EXPECT_TRUE(image.empty());
  EXPECT_EQ(wrapImage(describe(buffer, "16UC1", 320, 240, 640), image), InputError::kBadEncoding);
  // A step shorter than a row, zero sizes.
  EXPECT_EQ(wrapImage(describe(buffer, "bgr8", 320, 240, 320), image, &detail), InputError::kBadSize);
  EXPECT_NE(detail.find("step of 320"), std::string::npos);
  EXPECT_EQ(wrapImage(describe(buffer, "bgr8", 0, 240, 964), image), InputError::kBadSize);
  EXPECT_EQ(wrapImage(describe(buffer, "mono8", 320, 0, 320), image), InputError::kBadSize);
  // step x height beyond the data: one byte short, half the rows, no data at all, a height that would overflow
  // 32 bits.
  RawImage raw = describe(buffer, "bgr8", 320, 240, 964);
  raw.size = buffer.size() - 1;
  EXPECT_EQ(wrapImage(raw, image, &detail), InputError::kTruncated);
  EXPECT_NE(detail.find("231360"), std::string::npos) << detail;
  raw.size = buffer.size() / 2;
  EXPECT_EQ(wrapImage(raw, image), InputError::kTruncated);
  raw.data = nullptr;
  raw.size = 0;
  EXPECT_EQ(wrapImage(raw, image), InputError::kTruncated);
  raw = describe(buffer, "bgr8", 320, 60000, 200000);
  EXPECT_EQ(wrapImage(raw, image), InputError::kTruncated);
}

TEST(Input, MixedEncodingsSizesAndCorruptFramesAsTheNodeletFeedsThem)
{
  Gel small, large(640, 480, 10, 14), odd(203, 151, 6, 8);
  Gel* gels[] = { &small, &large, &odd };
  const char* encodings[] = { "mono8", "bgr8", "rgb8", "bgra8" };
  RotationDetector d;
  std::mt19937 rng(12);
  int processed = 0, contact = 0;
  cv::Size last_size;
  for (int i = 0; i < 150; ++i)
  {
    // Runs of 25 frames from one sensor size (a reference, then a press), encodings and corruption mixed in.
    Gel& gel = *gels[(i / 25) % 3];
    const int k = i % 25;
    const bool touching = k >= 8;
    cv::Mat bgr = gel.frame(touching, touching ? 0.4 * kDeg * std::max(0, k - 18) : 0.0, {}, 0, i);
    const std::string encoding = encodings[rng() % 4];
    const int kind = rng() % 10;  // 0: truncated, 1: all black, 2: step short of a row, else clean
    if (kind == 1)
      bgr.setTo(0);
    uint32_t step = 0;
    auto buffer =
        std::make_unique<std::vector<uint8_t>>(toBuffer(bgr, encoding, static_cast<int>(rng() % 3) * 4, step));
    RawImage raw = describe(*buffer, encoding, bgr.cols, bgr.rows, step);
    if (kind == 0)
    {
      buffer->resize(buffer->size() - step / 2 - 1);
      raw.data = buffer->data();
      raw.size = buffer->size();
    }
    if (kind == 2)
      raw.step = bgr.cols;
    cv::Mat image;
    std::string detail;
    const InputError wrapped = wrapImage(raw, image, &detail);
    Result r;
    if (wrapped == InputError::kNone)
      r = d.process(image, i * 0.04);
    // The nodelet's message goes away after the callback: scribble over it and free it.
    std::fill(buffer->begin(), buffer->end(), 0xAB);
    buffer.reset();
    image.release();

    if (encoding == std::string("bgra8"))
    {
      EXPECT_EQ(wrapped, InputError::kBadEncoding) << i;
      continue;
    }
    if (kind == 0)
    {
      EXPECT_EQ(wrapped, InputError::kTruncated) << i << ": " << encoding;
      continue;
    }
    if (kind == 2 && encoding != std::string("mono8"))
    {
      EXPECT_EQ(wrapped, InputError::kBadSize) << i << ": " << encoding;
      continue;
    }
    ASSERT_EQ(wrapped, InputError::kNone) << i << ": " << detail;
    if (kind == 1)
    {
      EXPECT_EQ(r.error, InputError::kBlack) << i;
      continue;
    }
    EXPECT_EQ(r.error, InputError::kNone) << i;
    if (bgr.size() != last_size && last_size.area() > 0)
    {
      EXPECT_TRUE(r.rereferenced) << i;
    }
    last_size = bgr.size();
    ++processed;
    contact += r.state != State::kNoContact ? 1 : 0;
  }
  EXPECT_GT(processed, 60);
  EXPECT_GT(contact, 10) << "the clean frames still make a reference and see the presses";
}
