// The tests' synthetic GelSight: a lit gel with a dot grid, a contact that turns, shifts and presses.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "rotation_detector/detector.h"

namespace rotation_detector
{
namespace test
{
constexpr double kDeg = M_PI / 180.0;

/// @p v turned by @p a (rad, clockwise on screen: x towards y).
inline cv::Point2d turned(const cv::Point2d& v, double a)
{
  return cv::Point2d(std::cos(a) * v.x - std::sin(a) * v.y, std::sin(a) * v.x + std::cos(a) * v.y);
}

/// A lit gel with a 7x9 (or 10x14) dot grid; inside the contact rectangle the dots turn by @p angle about the
/// contact centre, shift by @p shift and spread by @p spread (pressing), and the imprint is brighter. With
/// `dot_share` < 1 the dots turn by only that share of the imprint's angle (rotational slip).
class Gel
{
public:
  Gel(int w = 320, int h = 240, int rows = 7, int cols = 9) : w_(w), h_(h)
  {
    const double s = std::min(w / (cols + 0.5), h / (rows + 0.5));
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        dots_.emplace_back(w / 2.0 + (c - (cols - 1) / 2.0) * s, h / 2.0 + (r - (rows - 1) / 2.0) * s);
    radius_ = 0.17 * s;
    contact_ = cv::Rect2d(w * 0.2, h * 0.3, w * 0.6, h * 0.4);
  }

  /// The contact as shares of the image (x, y, width, height).
  void setContact(double x, double y, double w, double h) { contact_ = cv::Rect2d(w_ * x, h_ * y, w_ * w, h_ * h); }
  /// The default contact (0.6 x 0.4 of the image, centred) scaled by @p scale about its centre.
  void scaleContact(double scale) { setContact(0.5 - 0.3 * scale, 0.5 - 0.2 * scale, 0.6 * scale, 0.4 * scale); }
  double dot_share = 1.0;
  /// The imprint's motion beyond the dots: its extra turn (rad, about its centre) and shift (px). A shift alone is an
  /// outline moving over the gel (a mat peeling off); a turn is the object turning on under the gel.
  double outline_turn = 0.0;
  cv::Point2d outline_shift;
  /// > 0: the imprint is the gel this many grey levels brighter (a faint one), not the default flat colour.
  int imprint_lift = 0;
  /// px: each dot inside the contact displaced at random (standard deviation per axis, new each frame): a contact
  /// deforming (peeling off), its dots not moving as one body.
  double dot_jitter = 0.0;

  cv::Mat frame(bool touching, double angle = 0.0, cv::Point2d shift = {}, double spread = 0.0, unsigned seed = 0)
  {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    cv::Mat img(h_, w_, CV_8UC3);
    for (int y = 0; y < h_; ++y)
      for (int x = 0; x < w_; ++x)
        img.at<cv::Vec3b>(y, x) = cv::Vec3b(150 + 50 * x / w_, 130 + 40 * y / h_, 110);
    const cv::Point2d c(contact_.x + contact_.width / 2, contact_.y + contact_.height / 2);
    if (touching)
    {
      const cv::Point2d at = c + shift + outline_shift;
      cv::RotatedRect imprint(cv::Point2f(at.x, at.y), cv::Size2f(contact_.width, contact_.height),
                              static_cast<float>((angle + outline_turn) / kDeg));
      cv::Point2f p[4];
      imprint.points(p);
      std::vector<cv::Point> poly(p, p + 4);
      if (imprint_lift > 0)
      {
        cv::Mat lift = cv::Mat::zeros(img.size(), CV_8UC3);
        cv::fillConvexPoly(lift, poly, cv::Scalar::all(imprint_lift), cv::LINE_AA);
        img += lift;
      }
      else
      {
        cv::fillConvexPoly(img, poly, cv::Scalar(185, 170, 150), cv::LINE_AA);
      }
    }
    for (const auto& d : dots_)
    {
      cv::Point2d q = d;
      if (touching && contact_.contains(d))
      {
        const cv::Point2d v = d - c;
        q = c + turned(v, dot_share * angle);
        q += shift + spread * v;
        if (dot_jitter > 0)
          q += dot_jitter * cv::Point2d(noise(rng), noise(rng));
      }
      cv::circle(img, cv::Point(cvRound(q.x * 16), cvRound(q.y * 16)), cvRound(radius_ * 16), cv::Scalar(40, 40, 40),
                 cv::FILLED, cv::LINE_AA, 4);
    }
    cv::Mat n(img.size(), CV_16SC3);
    cv::randn(n, 0, 1.5);
    cv::Mat out;
    img.convertTo(out, CV_16SC3);
    out += n;
    out.convertTo(img, CV_8UC3);
    return img;
  }

private:
  int w_, h_;
  double radius_;
  std::vector<cv::Point2d> dots_;
  cv::Rect2d contact_;
};

/// Frames of @p gel from frame @p f on (advanced): @p n pressed (turned by @p angle) or free; every result.
inline std::vector<Result> run(RotationDetector& d, Gel& gel, int& f, int n, bool touching, double angle = 0.0,
                               double fps = 25.0)
{
  std::vector<Result> out;
  for (int i = 0; i < n; ++i, ++f)
    out.push_back(d.process(gel.frame(touching, angle, {}, 0, f), f / fps));
  return out;
}

/// A motion for grasp(): the contact turns by @p step (rad) more each frame, without shift or spread.
inline auto turning(double step)
{
  return [step](int k, double& a, cv::Point2d& s, double& sp)
  {
    a = step * k;
    s = {};
    sp = 0;
  };
}

/// A motion for grasp(): turning() up to frame @p last, then at @p jump (rad), further than the contact can turn in
/// one frame (its registration refused).
inline auto turningThenJumping(double step, int last, double jump)
{
  return [=](int k, double& a, cv::Point2d& s, double& sp)
  {
    turning(step)(k, a, s, sp);
    a = k <= last ? a : jump;
  };
}

/// Runs frames through the detector: idle, press, hold, then `motion(k)` for k = 1..n; returns every result.
template <typename Motion>
std::vector<Result> grasp(RotationDetector& d, Gel& gel, int n, Motion motion, double fps = 25.0)
{
  int f = 0;
  std::vector<Result> out = run(d, gel, f, 5, false, 0.0, fps);
  const std::vector<Result> pressed = run(d, gel, f, 20, true, 0.0, fps);
  out.insert(out.end(), pressed.begin(), pressed.end());
  for (int k = 1; k <= n; ++k, ++f)
  {
    double angle;
    cv::Point2d shift;
    double spread;
    motion(k, angle, shift, spread);
    out.push_back(d.process(gel.frame(true, angle, shift, spread, f), f / fps));
  }
  return out;
}
}  // namespace test
}  // namespace rotation_detector
