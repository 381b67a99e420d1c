#include "gelsight_driver/image_decoding.h"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include <jpeglib.h>
// jpeglib.h must come first: jerror.h needs its types.
#include <jerror.h>

#include <opencv2/imgcodecs.hpp>

namespace gelsight_driver
{
namespace
{
/// libjpeg's error manager, extended with a jump back to decodeJpeg() and the message that caused it.
struct StrictErrorManager
{
  jpeg_error_mgr base;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void onError(j_common_ptr cinfo)
{
  auto* manager = reinterpret_cast<StrictErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, manager->message);
  std::longjmp(manager->jump, 1);
}

/// Warnings (level -1) mean libjpeg made up data it did not have: a truncated or corrupt frame. Fail on them.
void onMessage(j_common_ptr cinfo, int level)
{
  if (level >= 0)
  {
    return;  // trace messages
  }
  const int code = cinfo->err->msg_code;
  // Metadata only: the pixels are whole.
  if (code == JWRN_JFIF_MAJOR || code == JWRN_ADOBE_XFORM
#ifdef LIBJPEG_TURBO_VERSION_NUMBER
      || code == JWRN_BOGUS_ICC
#endif
  )
  {
    return;
  }
  onError(cinfo);
}

/// The decoding proper. No C++ object with a destructor lives in this frame: longjmp may leave it.
bool decodeInto(jpeg_decompress_struct* cinfo, StrictErrorManager* errors, const unsigned char* data, size_t size,
                cv::Mat* out)
{
  if (setjmp(errors->jump))
  {
    return false;
  }
  jpeg_create_decompress(cinfo);
  jpeg_mem_src(cinfo, const_cast<unsigned char*>(data), static_cast<unsigned long>(size));
  jpeg_read_header(cinfo, TRUE);
  if (cinfo->jpeg_color_space == JCS_CMYK || cinfo->jpeg_color_space == JCS_YCCK)
  {
    std::snprintf(errors->message, sizeof(errors->message), "CMYK JPEGs are not supported");
    return false;
  }
  const bool gray = cinfo->num_components == 1;
  cinfo->out_color_space = gray ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_start_decompress(cinfo);
  out->create(static_cast<int>(cinfo->output_height), static_cast<int>(cinfo->output_width), gray ? CV_8UC1 : CV_8UC3);
  while (cinfo->output_scanline < cinfo->output_height)
  {
    JSAMPROW row = out->ptr<unsigned char>(static_cast<int>(cinfo->output_scanline));
    jpeg_read_scanlines(cinfo, &row, 1);
  }
  // Reads up to the end marker: a scan cut short is reported here at the latest.
  jpeg_finish_decompress(cinfo);
  return true;
}
}  // namespace

bool looksLikeJpeg(const unsigned char* data, size_t size)
{
  return size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF;
}

std::string decodeJpeg(const unsigned char* data, size_t size, cv::Mat& out)
{
  out.release();
  if (data == nullptr || !looksLikeJpeg(data, size))
  {
    return "not a JPEG (no start-of-image marker)";
  }
  jpeg_decompress_struct cinfo;
  StrictErrorManager errors;
  std::memset(&cinfo, 0, sizeof(cinfo));
  cinfo.err = jpeg_std_error(&errors.base);
  errors.base.error_exit = onError;
  errors.base.emit_message = onMessage;
  errors.message[0] = '\0';
  cv::Mat image;
  const bool ok = decodeInto(&cinfo, &errors, data, size, &image);
  jpeg_destroy_decompress(&cinfo);
  if (!ok)
  {
    return std::string("corrupt or truncated JPEG (") + errors.message + ")";
  }
  out = image;
  return "";
}

std::string readImageFile(const std::string& path, cv::Mat& out)
{
  out.release();
  std::ifstream file(path, std::ios::binary);
  if (!file)
  {
    return "cannot read " + path + ": " + std::strerror(errno);
  }
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (file.bad())
  {
    return "cannot read " + path + ": " + std::strerror(errno);
  }
  if (looksLikeJpeg(bytes.data(), bytes.size()))
  {
    const std::string error = decodeJpeg(bytes.data(), bytes.size(), out);
    return error.empty() ? error : error + " in " + path;
  }
  try
  {
    // PNG, TIFF, WebP, BMP and PNM: OpenCV's decoders fail on a truncated file instead of padding it.
    out = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  }
  catch (const cv::Exception& e)
  {
    out.release();
    return "cannot decode " + path + ": " + e.what();
  }
  if (out.empty())
  {
    return "cannot decode " + path + " (corrupt, truncated or not an image)";
  }
  return "";
}

}  // namespace gelsight_driver
