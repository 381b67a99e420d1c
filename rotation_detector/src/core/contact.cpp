#include "rotation_detector/contact.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace rotation_detector
{
TextureMap textureMap(const cv::Mat& gray, const cv::Mat& dots, double spacing)
{
  // Halved (the area resampling's fast path) while the spacing stays >= 10 px: the resampling is the fine scale.
  cv::Mat g = gray, small_dots = dots;
  double scale = 1.0;
  while (spacing * scale >= 20.0 && g.cols >= 32 && g.rows >= 32)
  {
    const cv::Size half(g.cols / 2, g.rows / 2);
    const cv::Rect even(0, 0, half.width * 2, half.height * 2);
    cv::resize(g(even), g, half, 0, 0, cv::INTER_AREA);
    if (!small_dots.empty())
    {
      cv::resize(small_dots(even), small_dots, half, 0, 0, cv::INTER_AREA);
    }
    scale *= 0.5;
  }
  cv::Mat valid;
  if (dots.empty())
  {
    valid = cv::Mat(g.size(), CV_8U, cv::Scalar(255));
  }
  else
  {
    // Any dot pixel makes a small pixel invalid, and a ring of 0.2 spacings round it (the dots' halos).
    cv::compare(small_dots, 0, valid, cv::CMP_EQ);
    const int ring = std::max(1, static_cast<int>(std::lround(0.2 * spacing * scale)));
    cv::erode(valid, valid, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * ring + 1, 2 * ring + 1)));
  }
  // The coarse scale: the mean over the valid pixels (normalised convolution, so that the dots leave no edges) of a
  // box of 0.44 spacings applied twice (a Gaussian of sigma ~0.18 spacings), O(1) per pixel; value and weight in
  // the two channels of one image.
  cv::Mat v, gv, both, coarse;
  valid.convertTo(v, CV_32F, 1.0 / 255.0);
  g.convertTo(gv, CV_32F);
  cv::Mat planes[] = { gv.mul(v), v };
  cv::merge(planes, 2, both);
  const int box = std::max(3, static_cast<int>(0.44 * spacing * scale) | 1);
  cv::blur(both, coarse, cv::Size(box, box), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  cv::blur(coarse, coarse, cv::Size(box, box), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  const int border = box / 2;
  TextureMap out;
  out.detail = cv::Mat(g.size(), CV_32F, cv::Scalar(-1.0f));
  out.brightness = cv::mean(g)[0];
  double sum = 0.0;
  int n = 0;
  for (int y = border; y < g.rows - border; ++y)
  {
    const uint8_t* ok = valid.ptr<uint8_t>(y);
    const float* f = gv.ptr<float>(y);
    const cv::Vec2f* c = coarse.ptr<cv::Vec2f>(y);
    float* d = out.detail.ptr<float>(y);
    for (int x = border; x < g.cols - border; ++x)
    {
      if (ok[x] && c[x][1] > 0.05f)
      {
        const float detail = f[x] - c[x][0] / c[x][1];
        d[x] = detail * detail;
        sum += d[x];
        ++n;
      }
    }
  }
  out.texture = n > 0 && out.brightness > 1.0 ? std::sqrt(sum / n) / out.brightness : 0.0;
  return out;
}

RegionTexture TextureMap::split(const cv::Mat& region) const
{
  double sum[2] = { 0.0, 0.0 };
  int n[2] = { 0, 0 };
  for (int y = 0; y < detail.rows; ++y)
  {
    const float* d = detail.ptr<float>(y);
    const uint8_t* in = region.ptr<uint8_t>(y);
    for (int x = 0; x < detail.cols; ++x)
    {
      if (d[x] >= 0)
      {
        const int k = in[x] != 0 ? 0 : 1;
        sum[k] += d[x];
        ++n[k];
      }
    }
  }
  const auto rms = [this](double s, int count)
  { return count > 0 && brightness > 1.0 ? std::sqrt(s / count) / brightness : 0.0; };
  RegionTexture out;
  out.inside = rms(sum[0], n[0]);
  out.outside = rms(sum[1], n[1]);
  out.inside_pixels = n[0];
  out.outside_pixels = n[1];
  return out;
}

EdgeDirection edgeDirection(const cv::Mat& map, const cv::Mat& mask, const cv::Mat& valid)
{
  EdgeDirection out;
  if (map.empty() || mask.empty())
  {
    return out;
  }
  cv::Mat region, gx, gy;
  cv::resize(mask, region, map.size(), 0, 0, cv::INTER_AREA);
  cv::dilate(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
  if (!valid.empty())
  {
    // Not where the 3x3 gradient reaches into a masked dot: the holes' rims are edges of the mask, not the imprint.
    cv::Mat solid;
    cv::erode(valid, solid, cv::Mat());
    cv::Mat kept;
    cv::compare(solid, 0.5, kept, cv::CMP_GE);
    region &= kept;
  }
  cv::Sobel(map, gx, CV_32F, 1, 0, 3);
  cv::Sobel(map, gy, CV_32F, 0, 1, 3);
  double xx = 0.0, yy = 0.0, xy = 0.0;
  for (int y = 1; y < map.rows - 1; ++y)  // Sobel's border rows and columns hold no gradient of the map
  {
    const uint8_t* in = region.ptr<uint8_t>(y);
    const float *a = gx.ptr<float>(y), *b = gy.ptr<float>(y);
    for (int x = 1; x < map.cols - 1; ++x)
    {
      if (in[x])
      {
        xx += a[x] * a[x];
        yy += b[x] * b[x];
        xy += a[x] * b[x];
      }
    }
  }
  const double trace = xx + yy;
  if (!(trace > 1e-9))
  {
    return out;
  }
  out.valid = true;
  out.coherence = std::sqrt((xx - yy) * (xx - yy) + 4.0 * xy * xy) / trace;
  // The gradients' dominant orientation, turned by 90 deg: the edges run across their gradients.
  double angle = 0.5 * std::atan2(2.0 * xy, xx - yy) + M_PI / 2;
  if (angle > M_PI / 2)
  {
    angle -= M_PI;
  }
  out.angle = angle;
  return out;
}

double ContactMap::flickerGain(const cv::Mat& bgr, const cv::Mat& reference)
{
  // Flicker: a global gain between the frame and the reference, from a sparse robust sample.
  std::vector<float> ratios;
  ratios.reserve(1200);
  const int step = std::max(4, static_cast<int>(std::sqrt(bgr.size().area() / 1000.0)));
  for (int y = step / 2; y < bgr.rows; y += step)
  {
    const cv::Vec3b* a = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* b = reference.ptr<cv::Vec3b>(y);
    for (int x = step / 2; x < bgr.cols; x += step)
    {
      const float ref = b[x][0] + b[x][1] + b[x][2];
      if (ref > 30)
      {
        ratios.push_back((a[x][0] + a[x][1] + a[x][2]) / ref);
      }
    }
  }
  if (ratios.empty())
  {
    return 1.0;
  }
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

void ContactMap::update(const cv::Mat& bgr, const cv::Mat& reference, const cv::Mat& dots_now,
                        const cv::Mat& reference_dots, int kernel, double threshold, double min_area, bool learn_noise)
{
  cv::Mat scaled;
  reference.convertTo(scaled, CV_8UC3, flickerGain(bgr, reference));
  cv::absdiff(bgr, scaled, work_);
  // Contact map: the largest change over the colour channels (the paper), with the dots masked out.
  cv::Mat channels[3];
  cv::split(work_, channels);
  cv::max(channels[0], channels[1], diff_);
  cv::max(diff_, channels[2], diff_);
  cv::Mat dots;
  cv::dilate(dots_now, dots, cv::Mat(), cv::Point(-1, -1), 2);
  cv::bitwise_or(dots, reference_dots, dots);
  diff_.setTo(0, dots);
  cv::bitwise_not(dots, valid_);
  // Smooth over the valid pixels only, so that masked dots leave no holes.
  cv::blur(diff_, smooth_, cv::Size(kernel, kernel));
  cv::blur(valid_, norm_, cv::Size(kernel, kernel));
  cv::Mat smooth_f, norm_f;
  smooth_.convertTo(smooth_f, CV_32F);
  norm_.convertTo(norm_f, CV_32F, 1.0 / 255.0);
  smooth_f /= cv::max(norm_f, 0.05f);

  scale_ = std::min(1.0, 160.0 / bgr.cols);
  cv::resize(smooth_f, small_, cv::Size(), scale_, scale_, cv::INTER_AREA);
  cv::resize(norm_f, small_valid_, small_.size(), 0, 0, cv::INTER_AREA);

  if (threshold <= 0)
  {
    threshold = std::max(6.0, 4.0 * noise_);
  }
  cv::Mat mask;
  cv::compare(smooth_f, threshold, mask, cv::CMP_GT);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  mask_ = cv::Mat::zeros(bgr.size(), CV_8U);
  for (size_t i = 0; i < contours.size(); ++i)
  {
    if (cv::contourArea(contours[i]) >= 0.5 * min_area)
    {
      cv::drawContours(mask_, contours, static_cast<int>(i), cv::Scalar(255), cv::FILLED);
    }
  }
  area_ = cv::countNonZero(mask_);
  if (learn_noise && area_ == 0)
  {
    learnNoise(smooth_f);
  }
}

void ContactMap::learnNoise(const cv::Mat& smooth)
{
  // The noise of the contact map while nothing touches: the 99th percentile of the smoothed map.
  cv::Mat small;
  smooth.convertTo(small, CV_8U);
  int hist[256] = { 0 };
  for (int y = 0; y < small.rows; y += 2)
  {
    const uint8_t* row = small.ptr<uint8_t>(y);
    for (int x = 0; x < small.cols; x += 2)
    {
      ++hist[row[x]];
    }
  }
  int total = 0;
  for (int v : hist)
    total += v;
  int count = 0, level = 0;
  for (; level < 255; ++level)
  {
    count += hist[level];
    if (count >= 0.99 * total)
      break;
  }
  noise_ = 0.9 * noise_ + 0.1 * (level / 2.0);
}

bool ImprintRegistration::start(const cv::Mat& mask, const cv::Mat& map, double scale, int kernel)
{
  tracking_ = false;
  const cv::Rect full = cv::boundingRect(mask);
  const int margin = 3;
  const cv::Rect box =
      cv::Rect(static_cast<int>(full.x * scale) - margin, static_cast<int>(full.y * scale) - margin,
               static_cast<int>(full.width * scale) + 2 * margin, static_cast<int>(full.height * scale) + 2 * margin) &
      cv::Rect(0, 0, map.cols, map.rows);
  kernel_ = std::max(1.0, kernel * scale);
  sigma_ = base_angle_ = base_variance_ = 0.0;
  rekeyed_ = 0;
  key_map_.release();
  tracking_ = setTemplate(map, box);
  return tracking_;
}

bool ImprintRegistration::setTemplate(const cv::Mat& key, const cv::Rect& box)
{
  if (box.width < 8 || box.height < 8)
  {
    return false;
  }
  cv::Mat templ = key(box).clone();
  const double information = rotationInformation(templ, kernel_);
  if (!(information > 0))
  {
    return false;
  }
  template_ = templ;
  cv::GaussianBlur(template_, smooth_template_, cv::Size(3, 3), 0, 0);
  information_ = information;
  warp_ = (cv::Mat_<float>(2, 3) << 1, 0, box.x, 0, 1, box.y);
  cv::Scalar mean, dev;
  cv::meanStdDev(template_, mean, dev);
  variance_ = dev[0] * dev[0];
  return true;
}

cv::Rect ImprintRegistration::keyBox() const
{
  const float w = static_cast<float>(template_.cols), h = static_cast<float>(template_.rows);
  std::vector<cv::Point2f> corners = { { 0, 0 }, { w, 0 }, { 0, h }, { w, h } };
  cv::transform(corners, corners, key_warp_);
  return cv::boundingRect(corners) & cv::Rect(0, 0, key_map_.cols, key_map_.rows);
}

namespace
{
/// The rotation (rad) of a 2x3 CV_32F Euclidean warp.
double warpAngle(const cv::Mat& warp)
{
  return std::atan2(warp.at<float>(1, 0), warp.at<float>(0, 0));
}

/// A frame's map prepared for correlate(): smoothed by a 3x3 Gaussian, its gradients, and where a pixel's 3x3
/// neighbourhood is valid (empty: everywhere). Computed once per frame, for the template and the key frame alike.
struct EccImage
{
  cv::Mat image, gx, gy, usable;
};

EccImage eccImage(const cv::Mat& map, const cv::Mat& mask)
{
  EccImage out;
  cv::GaussianBlur(map, out.image, cv::Size(3, 3), 0, 0);
  const cv::Matx13f dx(-0.5f, 0.0f, 0.5f);
  cv::filter2D(out.image, out.gx, -1, dx);
  cv::filter2D(out.image, out.gy, -1, dx.t());
  if (!mask.empty())
  {
    cv::erode(mask, out.usable, cv::Mat());  // valid over the 3x3 neighbourhood the smoothing reads
  }
  return out;
}

/// Enhanced correlation coefficient (Evangelidis and Psarakis 2008) of the prepared map @p in against the template
/// @p t (smoothed like it) from @p warp (a 2x3 CV_32F Euclidean warp, template -> map), which it refines by
/// Gauss-Newton steps on the rotation and shift: the correlation, or -1 where it did not converge (a flat or vanished
/// imprint). A template pixel counts where it lands inside the map on a usable pixel. The same algorithm as
/// cv::findTransformECC (MOTION_EUCLIDEAN), in one pass over the template per step: that one spends most of its time
/// in a dozen passes of whole-image operations per step.
double correlate(const cv::Mat& t, const EccImage& in, cv::Mat& warp)
{
  constexpr int kSteps = 30;
  constexpr double kEps = 1e-4;
  const cv::Mat &image = in.image, &gx = in.gx, &gy = in.gy, &usable = in.usable;
  const int w = image.cols, h = image.rows;
  double theta = warpAngle(warp);
  double tx = warp.at<float>(0, 2), ty = warp.at<float>(1, 2);
  double rho = -1.0, last_rho = -kEps;
  for (int step = 0; step < kSteps && std::abs(rho - last_rho) >= kEps; ++step)
  {
    const double c = std::cos(theta), s = std::sin(theta);
    // Sums over the usable pixels: counts, the image (i) and template (t) values, their products, the Jacobian J of
    // i with respect to (theta, tx, ty), its products with i and t, and J^T J.
    double n = 0, si = 0, st = 0, sii = 0, stt = 0, sti = 0;
    cv::Vec3d sj(0, 0, 0), sji(0, 0, 0), sjt(0, 0, 0);
    cv::Matx33d jj = cv::Matx33d::zeros();
    for (int y = 0; y < t.rows; ++y)
    {
      const float* tp = t.ptr<float>(y);
      for (int x = 0; x < t.cols; ++x)
      {
        const double u = c * x - s * y + tx, v = s * x + c * y + ty;
        if (!(u >= 0 && v >= 0 && u < w - 1 && v < h - 1))
        {
          continue;
        }
        const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
        if (!usable.empty() && !usable.at<uint8_t>(cvRound(v), cvRound(u)))
        {
          continue;
        }
        const double fu = u - u0, fv = v - v0;
        const auto sample = [&](const cv::Mat& m)
        {
          const float* r0 = m.ptr<float>(v0) + u0;
          const float* r1 = m.ptr<float>(v0 + 1) + u0;
          return (1 - fv) * ((1 - fu) * r0[0] + fu * r0[1]) + fv * ((1 - fu) * r1[0] + fu * r1[1]);
        };
        const double i = sample(image), ix = sample(gx), iy = sample(gy), tv = tp[x];
        const cv::Vec3d j(ix * (-x * s - y * c) + iy * (x * c - y * s), ix, iy);
        n += 1;
        si += i;
        st += tv;
        sii += i * i;
        stt += tv * tv;
        sti += tv * i;
        sj += j;
        sji += i * j;
        sjt += tv * j;
        jj += j * j.t();
      }
    }
    if (n < 8)
    {
      return -1.0;
    }
    // Zero-mean image and template over the usable pixels.
    const double mi = si / n, mt = st / n;
    const double image_norm2 = sii - n * mi * mi, template_norm2 = stt - n * mt * mt;
    const double correlation = sti - n * mi * mt;
    const cv::Vec3d image_projection = sji - mi * sj, template_projection = sjt - mt * sj;
    cv::Matx33d inverse;
    if (!(image_norm2 > 0 && template_norm2 > 0) || cv::invert(jj, inverse, cv::DECOMP_SVD) == 0)
    {
      return -1.0;
    }
    last_rho = rho;
    rho = correlation / std::sqrt(image_norm2 * template_norm2);
    const cv::Vec3d image_hessian = inverse * image_projection;
    const double lambda_n = image_norm2 - image_projection.dot(image_hessian);
    const double lambda_d = correlation - template_projection.dot(image_hessian);
    if (!std::isfinite(rho) || !(lambda_d > 0))
    {
      return -1.0;  // the correlation would be minimised: uncorrelated or not overlapping
    }
    const double lambda = lambda_n / lambda_d;
    // The step: J^T (lambda t - i), both zero-mean, through the Hessian's inverse.
    const cv::Vec3d delta = inverse * (lambda * template_projection - image_projection);
    theta += delta[0];
    tx += delta[1];
    ty += delta[2];
  }
  warp = (cv::Mat_<float>(2, 3) << std::cos(theta), -std::sin(theta), tx, std::sin(theta), std::cos(theta), ty);
  return rho;
}
}  // namespace

double ImprintRegistration::rotationInformation(const cv::Mat& map, double kernel)
{
  // Fisher information of the angle in the registration (rotation and shift), per unit pixel noise variance:
  // the Schur complement of the shift in J^T J, with J = [grad . (-y, x), grad] about the box centre. A box of
  // straight edges or texture holds much of it, a round blob little.
  cv::Mat gx, gy;
  cv::Sobel(map, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(map, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  const double cx = 0.5 * (map.cols - 1), cy = 0.5 * (map.rows - 1);
  cv::Matx33d f = cv::Matx33d::zeros();
  for (int y = 1; y < map.rows - 1; ++y)
  {
    const float* px = gx.ptr<float>(y);
    const float* py = gy.ptr<float>(y);
    for (int x = 1; x < map.cols - 1; ++x)
    {
      const cv::Vec3d j(-(y - cy) * px[x] + (x - cx) * py[x], px[x], py[x]);
      f += j * j.t();
    }
  }
  cv::Matx33d inverse;
  if (cv::invert(f, inverse, cv::DECOMP_SVD) == 0 || !(inverse(0, 0) > 0))
  {
    return 0.0;
  }
  // The map is smoothed over k x k pixels before it is downsized: neighbouring pixels share their noise.
  return 1.0 / (inverse(0, 0) * kernel * kernel);
}

bool ImprintRegistration::track(const cv::Mat& map, const cv::Mat& valid, double min_quality, double max_turn,
                                double& angle, double& sigma, double& quality)
{
  if (!tracking_)
  {
    return false;
  }
  // The rotation and shift that map the template onto this frame's imprint, from the last pose. Its correlation
  // says whether the imprint is still the same; a pixel counts where most of what it was smoothed from is gel, not a
  // dot.
  cv::Mat mask;
  if (!valid.empty())
  {
    cv::compare(valid, 0.5, mask, cv::CMP_GT);
  }
  const auto plausible = [&](double correlation, double turn)
  {
    return correlation >= min_quality &&
           (max_turn <= 0 || std::abs(std::remainder(turn, 2 * M_PI)) <= max_turn + 3.0 * sigma_);
  };
  const EccImage in = eccImage(map, mask);
  cv::Mat warp = warp_.clone();
  double correlation = correlate(smooth_template_, in, warp);
  if (!plausible(correlation, warpAngle(warp) - warpAngle(warp_)))
  {
    // Against the last frame registered well, from its pose: that frame's imprint is the template from now on.
    if (key_map_.empty() || map.size() != key_map_.size())
    {
      return false;
    }
    const cv::Rect box = keyBox();
    if (box.width < 8 || box.height < 8)
    {
      return false;
    }
    cv::Mat key_warp = (cv::Mat_<float>(2, 3) << 1, 0, box.x, 0, 1, box.y);
    cv::Mat key;
    cv::GaussianBlur(key_map_(box), key, cv::Size(3, 3), 0, 0);
    correlation = correlate(key, in, key_warp);
    const double carried = base_angle_ + warpAngle(key_warp_),
                 carried_variance = base_variance_ + key_sigma_ * key_sigma_;
    if (correlation < kKeyQuality ||
        !plausible(correlation, carried + warpAngle(key_warp) - (base_angle_ + warpAngle(warp_))) ||
        !setTemplate(key_map_, box))
    {
      return false;
    }
    base_angle_ = carried;
    base_variance_ = carried_variance;
    warp = key_warp;
    ++rekeyed_;
  }
  warp_ = warp;
  quality = correlation;
  angle = base_angle_ + warpAngle(warp);
  // The residual's share of the map's variance is 1 - rho^2 of the correlation.
  const double noise = std::max(1e-6, (1.0 - correlation * correlation) * variance_);
  sigma_ = std::sqrt(noise / information_);
  sigma = std::sqrt(base_variance_ + sigma_ * sigma_);
  if (correlation >= kKeyQuality)
  {
    map.copyTo(key_map_);
    warp.copyTo(key_warp_);
    key_sigma_ = sigma_;
  }
  return true;
}

}  // namespace rotation_detector
