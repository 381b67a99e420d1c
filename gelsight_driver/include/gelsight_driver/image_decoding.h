/**
 * @file image_decoding.h
 * @brief Decoding that never hands back half a picture: JPEG through libjpeg with every sign of missing or
 *        corrupt data (a premature end, a scan cut short, stray bytes) treated as an error, and image files.
 *        No ROS in here.
 *
 * OpenCV's imread/imdecode and FFmpeg's MJPEG decoder return a truncated JPEG as a whole-sized image whose
 * missing part is grey or garbage, with only a warning on stderr; these functions reject it instead.
 */
#pragma once

#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

namespace gelsight_driver
{
/// True when @p data starts like a JPEG (SOI marker FF D8 followed by another marker).
bool looksLikeJpeg(const unsigned char* data, size_t size);

/**
 * Decodes the JPEG in @p data strictly into @p out: CV_8UC3 BGR, or CV_8UC1 for a grayscale JPEG.
 *
 * Fails (returns a sentence saying why, @p out left empty) when the data is not a JPEG, is cut short (with or
 * without an end marker appended), or when libjpeg reports corrupt entropy-coded data, extraneous bytes or a
 * bad progression; warnings about metadata only (JFIF revision, Adobe transform code, ICC profile) are ignored.
 * CMYK JPEGs are refused. Returns an empty string on success.
 */
std::string decodeJpeg(const unsigned char* data, size_t size, cv::Mat& out);

/**
 * Reads the image file @p path into @p out as cv::imread(path, IMREAD_UNCHANGED) would, except that JPEG files
 * (recognised by their content) go through decodeJpeg(). Returns an empty string on success, else a sentence
 * naming the file and what is wrong (missing, unreadable, corrupt or truncated); @p out is then empty.
 */
std::string readImageFile(const std::string& path, cv::Mat& out);

}  // namespace gelsight_driver
