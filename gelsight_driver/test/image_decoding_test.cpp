// Strict JPEG decoding and image files: nothing that did not decode whole comes out.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "gelsight_driver/image_decoding.h"

using gelsight_driver::decodeJpeg;

namespace
{
cv::Mat noise(int width, int height, int type = CV_8UC3)
{
  cv::Mat image(height, width, type);
  cv::RNG rng(7);
  rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(30), cv::Scalar::all(230));
  return image;
}

std::vector<unsigned char> encode(const cv::Mat& image, const std::string& ext = ".jpg")
{
  std::vector<unsigned char> bytes;
  EXPECT_TRUE(cv::imencode(ext, image, bytes));
  return bytes;
}

std::string tempFile(const std::string& name, const std::vector<unsigned char>& bytes)
{
  const std::string path = "/tmp/gelsight_decoding_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return path;
}
}  // namespace

TEST(DecodeJpeg, WholeJpegDecodesAsOpenCvDoes)
{
  const auto bytes = encode(noise(96, 64));
  cv::Mat out;
  ASSERT_EQ(decodeJpeg(bytes.data(), bytes.size(), out), "");
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(out.size(), cv::Size(96, 64));
  // The same libjpeg with the same settings: pixel for pixel what imdecode gives.
  EXPECT_EQ(cv::norm(out, cv::imdecode(bytes, cv::IMREAD_COLOR), cv::NORM_INF), 0.0);
}

TEST(DecodeJpeg, GrayJpegStaysGray)
{
  const auto bytes = encode(noise(40, 30, CV_8UC1));
  cv::Mat out;
  ASSERT_EQ(decodeJpeg(bytes.data(), bytes.size(), out), "");
  EXPECT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(out, cv::imdecode(bytes, cv::IMREAD_GRAYSCALE), cv::NORM_INF), 0.0);
}

TEST(DecodeJpeg, TruncatedJpegIsRejected)
{
  const auto bytes = encode(noise(96, 64));
  for (size_t keep : { bytes.size() / 4, bytes.size() / 2, bytes.size() - 2, bytes.size() - 1 })
  {
    cv::Mat out;
    const std::string error = decodeJpeg(bytes.data(), keep, out);
    EXPECT_NE(error.find("truncated"), std::string::npos) << keep << " of " << bytes.size() << ": " << error;
    EXPECT_TRUE(out.empty());
  }
  // OpenCV alone takes it: a whole-sized image, the missing part grey.
  std::vector<unsigned char> half(bytes.begin(), bytes.begin() + bytes.size() / 2);
  EXPECT_FALSE(cv::imdecode(half, cv::IMREAD_COLOR).empty());
}

TEST(DecodeJpeg, CutJpegWithEndMarkerAppendedIsRejected)
{
  const auto bytes = encode(noise(96, 64));
  std::vector<unsigned char> cut(bytes.begin(), bytes.begin() + bytes.size() / 2);
  cut.push_back(0xFF);
  cut.push_back(0xD9);
  cv::Mat out;
  const std::string error = decodeJpeg(cut.data(), cut.size(), out);
  EXPECT_NE(error.find("premature end of data segment"), std::string::npos) << error;
  EXPECT_TRUE(out.empty());
}

TEST(DecodeJpeg, CorruptScanIsRejected)
{
  auto bytes = encode(noise(96, 64));
  // Stray marker-like bytes in the middle of the entropy-coded data.
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 16; ++i)
  {
    bytes[i] = 0xFF;
  }
  cv::Mat out;
  EXPECT_NE(decodeJpeg(bytes.data(), bytes.size(), out), "");
  EXPECT_TRUE(out.empty());
}

TEST(DecodeJpeg, NotAJpegIsRejected)
{
  const auto png = encode(noise(8, 8), ".png");
  cv::Mat out;
  EXPECT_NE(decodeJpeg(png.data(), png.size(), out).find("not a JPEG"), std::string::npos);
  EXPECT_NE(decodeJpeg(nullptr, 0, out), "");
  EXPECT_FALSE(gelsight_driver::looksLikeJpeg(png.data(), png.size()));
}

TEST(ReadImageFile, TruncatedFilesOfEveryFormatAreRejected)
{
  const cv::Mat image = noise(64, 48);
  for (const std::string ext : { ".jpg", ".png", ".bmp", ".tif", ".webp", ".ppm" })
  {
    const auto bytes = encode(image, ext);
    const std::string whole = tempFile("whole" + ext, bytes);
    cv::Mat out;
    EXPECT_EQ(gelsight_driver::readImageFile(whole, out), "") << ext;
    EXPECT_EQ(out.size(), image.size()) << ext;
    const std::string cut =
        tempFile("cut" + ext, std::vector<unsigned char>(bytes.begin(), bytes.begin() + bytes.size() * 6 / 10));
    const std::string error = gelsight_driver::readImageFile(cut, out);
    EXPECT_NE(error.find(cut), std::string::npos) << ext << ": " << error;
    EXPECT_TRUE(out.empty()) << ext;
    std::remove(whole.c_str());
    std::remove(cut.c_str());
  }
  cv::Mat out;
  EXPECT_NE(gelsight_driver::readImageFile("/tmp/gelsight_no_such_image.png", out).find("No such file"),
            std::string::npos);
}
