#include "rotation_detector/motion.h"

#include <algorithm>
#include <limits>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace rotation_detector
{
cv::Point2d RigidFit::center() const
{
  // Fixed point of p' = R (p - c0) + c0 + t: (I - R)(C - c0) = t.
  const double c = std::cos(angle), s = std::sin(angle);
  const double a = 1.0 - c, b = s;  // I - R = [[a, b], [-b, a]]
  const double det = a * a + b * b;
  if (det < 1e-12)
  {
    return centroid_from;
  }
  const double x = (a * translation.x - b * translation.y) / det;
  const double y = (b * translation.x + a * translation.y) / det;
  return centroid_from + cv::Point2d(x, y);
}

RigidFit fitRigid(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to,
                  const std::vector<double>& weights, double outlier_px, int iterations)
{
  RigidFit fit;
  const size_t n = std::min(from.size(), to.size());
  if (n < 2)
  {
    return fit;
  }
  std::vector<double> prior(n, 1.0);
  if (weights.size() == n)
  {
    prior = weights;
  }
  std::vector<double> w = prior;
  for (int it = 0; it <= iterations; ++it)
  {
    double sw = 0.0;
    cv::Point2d cf(0, 0), ct(0, 0);
    for (size_t i = 0; i < n; ++i)
    {
      sw += w[i];
      cf += w[i] * from[i];
      ct += w[i] * to[i];
    }
    if (sw <= 1e-9)
    {
      return RigidFit();
    }
    cf *= 1.0 / sw;
    ct *= 1.0 / sw;
    double sdot = 0.0, scross = 0.0;
    for (size_t i = 0; i < n; ++i)
    {
      const cv::Point2d a = from[i] - cf, b = to[i] - ct;
      sdot += w[i] * (a.x * b.x + a.y * b.y);
      scross += w[i] * (a.x * b.y - a.y * b.x);
    }
    fit.valid = true;
    fit.angle = std::atan2(scross, sdot);
    fit.centroid_from = cf;
    fit.translation = ct - cf;
    const double c = std::cos(fit.angle), s = std::sin(fit.angle);
    double ss = 0.0;
    int inliers = 0;
    std::vector<double> r(n);
    for (size_t i = 0; i < n; ++i)
    {
      const cv::Point2d a = from[i] - cf;
      const cv::Point2d pred(c * a.x - s * a.y + ct.x, s * a.x + c * a.y + ct.y);
      r[i] = cv::norm(to[i] - pred);
      ss += w[i] * r[i] * r[i];
    }
    fit.residual = std::sqrt(ss / sw);
    // Huber weights: full weight within outlier_px, falling as 1/r beyond; hard cut at 4x.
    for (size_t i = 0; i < n; ++i)
    {
      double h = r[i] <= outlier_px ? 1.0 : (r[i] > 4.0 * outlier_px ? 0.0 : outlier_px / r[i]);
      w[i] = prior[i] * h;
      inliers += (h == 1.0 && prior[i] > 0) ? 1 : 0;
    }
    fit.inliers = inliers;
  }
  return fit;
}

double rigidAngleSigma(const std::vector<cv::Point2d>& from, const std::vector<double>& weights, const RigidFit& fit,
                       double min_residual)
{
  double s1 = 0.0, s2 = 0.0;
  for (size_t i = 0; i < from.size(); ++i)
  {
    const double w = i < weights.size() ? weights[i] : 1.0;
    const cv::Point2d a = from[i] - fit.centroid_from;
    const double r2 = a.dot(a);
    s1 += w * r2;
    s2 += w * w * r2;
  }
  if (!fit.valid || s1 <= 1e-9)
  {
    return std::numeric_limits<double>::infinity();
  }
  const double residual = std::max(min_residual, fit.residual);
  return residual * std::sqrt(s2) / s1;
}

CenterFit fitCenter(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to, double min_motion,
                    double min_condition)
{
  CenterFit fit;
  const size_t n = std::min(from.size(), to.size());
  std::vector<cv::Point2d> d, m;
  for (size_t i = 0; i < n; ++i)
  {
    const cv::Point2d di = to[i] - from[i];
    if (cv::norm(di) >= min_motion)
    {
      d.push_back(di);
      m.push_back(0.5 * (to[i] + from[i]));
    }
  }
  if (d.size() < 3)
  {
    return fit;
  }
  std::vector<double> w(d.size(), 1.0);
  for (int it = 0; it < 4; ++it)
  {
    // Rows [dx dy] C = d . m, normalised by |d| so that every marker counts alike.
    double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
    for (size_t i = 0; i < d.size(); ++i)
    {
      const double len = cv::norm(d[i]);
      const double ux = d[i].x / len, uy = d[i].y / len;
      const double rhs = ux * m[i].x + uy * m[i].y;
      a11 += w[i] * ux * ux;
      a12 += w[i] * ux * uy;
      a22 += w[i] * uy * uy;
      b1 += w[i] * ux * rhs;
      b2 += w[i] * uy * rhs;
    }
    const double tr = a11 + a22, det = a11 * a22 - a12 * a12;
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    const double l1 = tr / 2 + disc, l2 = tr / 2 - disc;
    fit.condition = l1 > 0 ? l2 / l1 : 0.0;
    if (fit.condition < min_condition || std::abs(det) < 1e-12)
    {
      fit.valid = false;
      return fit;
    }
    fit.center = cv::Point2d((a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det);
    fit.valid = true;
    // Residual: distance of C from each marker's perpendicular bisector line.
    std::vector<double> r(d.size());
    for (size_t i = 0; i < d.size(); ++i)
    {
      const double len = cv::norm(d[i]);
      r[i] = std::abs((d[i].x * (fit.center.x - m[i].x) + d[i].y * (fit.center.y - m[i].y)) / len);
    }
    std::vector<double> sorted = r;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double scale = std::max(1.0, 3.0 * 1.4826 * sorted[sorted.size() / 2]);
    for (size_t i = 0; i < d.size(); ++i)
    {
      w[i] = r[i] <= scale ? 1.0 : 0.0;
    }
  }
  return fit;
}

AngleVote voteAngle(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to, const cv::Point2d& center,
                    double min_radius)
{
  AngleVote vote;
  std::vector<double> positive, negative;
  const size_t n = std::min(from.size(), to.size());
  for (size_t i = 0; i < n; ++i)
  {
    const cv::Point2d a = from[i] - center, b = to[i] - center;
    const double na = cv::norm(a), nb = cv::norm(b);
    if (na < min_radius || nb < min_radius)
    {
      continue;
    }
    const double cosine = std::max(-1.0, std::min(1.0, (a.x * b.x + a.y * b.y) / (na * nb)));
    const double theta = std::acos(cosine);
    const double moment = a.x * b.y - a.y * b.x;
    (moment >= 0 ? positive : negative).push_back(theta);
  }
  const size_t total = positive.size() + negative.size();
  if (total == 0)
  {
    return vote;
  }
  std::vector<double>& major = positive.size() >= negative.size() ? positive : negative;
  std::nth_element(major.begin(), major.begin() + major.size() / 2, major.end());
  vote.valid = true;
  vote.votes = static_cast<int>(total);
  vote.confidence = static_cast<double>(major.size()) / total;
  vote.angle = (&major == &positive ? 1.0 : -1.0) * major[major.size() / 2];
  return vote;
}

TranslationFit fitTranslation(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to)
{
  TranslationFit fit;
  const size_t n = std::min(from.size(), to.size());
  if (n == 0)
  {
    return fit;
  }
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < n; ++i)
  {
    const cv::Point2d d = to[i] - from[i];
    fit.mean += d;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  fit.mean *= 1.0 / n;
  fit.magnitude = cv::norm(fit.mean);
  // Singular values of the n x 2 displacement matrix: square roots of the eigenvalues of D^T D.
  const double tr = sxx + syy, det = sxx * syy - sxy * sxy;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double s1 = std::sqrt(std::max(0.0, tr / 2 + disc)), s2 = std::sqrt(std::max(0.0, tr / 2 - disc));
  fit.directionality = s1 > 1e-9 ? 1.0 - s2 / s1 : 0.0;
  return fit;
}

Orientation regionOrientation(const cv::Mat& mask)
{
  Orientation o;
  if (mask.empty())
  {
    return o;
  }
  const cv::Moments mo = cv::moments(mask, true);
  if (mo.m00 < 3)
  {
    return o;
  }
  o.area = mo.m00;
  o.centroid = cv::Point2d(mo.m10 / mo.m00, mo.m01 / mo.m00);
  const double mu20 = mo.mu20 / mo.m00, mu02 = mo.mu02 / mo.m00, mu11 = mo.mu11 / mo.m00;
  o.angle = 0.5 * std::atan2(2 * mu11, mu20 - mu02);
  const double common = std::sqrt(4 * mu11 * mu11 + (mu20 - mu02) * (mu20 - mu02));
  const double l1 = 0.5 * (mu20 + mu02 + common), l2 = 0.5 * (mu20 + mu02 - common);
  o.elongation = l2 > 1e-9 ? std::sqrt(l1 / l2) : 1e3;
  o.valid = true;
  return o;
}

double wrapHalfTurn(double angle)
{
  while (angle > M_PI / 2)
  {
    angle -= M_PI;
  }
  while (angle <= -M_PI / 2)
  {
    angle += M_PI;
  }
  return angle;
}

}  // namespace rotation_detector
