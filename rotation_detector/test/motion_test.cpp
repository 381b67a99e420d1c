// Known answers for the motion estimators: rigid fit, the paper's centre of rotation and vote, translation,
// region orientation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "rotation_detector/motion.h"

using namespace rotation_detector;

namespace
{
constexpr double kDeg = M_PI / 180.0;

/// A grid of points around (160, 120), turned by @p angle about @p center and shifted by @p shift, with noise.
void makeMotion(double angle, cv::Point2d center, cv::Point2d shift, double noise, std::vector<cv::Point2d>& from,
                std::vector<cv::Point2d>& to, unsigned seed = 1)
{
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  from.clear();
  to.clear();
  for (int y = -2; y <= 2; ++y)
  {
    for (int x = -3; x <= 3; ++x)
    {
      const cv::Point2d p(160 + 30 * x, 120 + 30 * y);
      const cv::Point2d d = p - center;
      const cv::Point2d q(center.x + std::cos(angle) * d.x - std::sin(angle) * d.y,
                          center.y + std::sin(angle) * d.x + std::cos(angle) * d.y);
      from.push_back(p);
      to.push_back(q + shift + cv::Point2d(n(rng), n(rng)));
    }
  }
}
}  // namespace

TEST(FitRigid, RecoversAngleAndCenterOfARotation)
{
  std::vector<cv::Point2d> from, to;
  makeMotion(7.0 * kDeg, cv::Point2d(170, 110), cv::Point2d(0, 0), 0.1, from, to);
  const RigidFit fit = fitRigid(from, to);
  ASSERT_TRUE(fit.valid);
  EXPECT_NEAR(fit.angle, 7.0 * kDeg, 0.1 * kDeg);
  ASSERT_TRUE(fit.hasCenter());
  EXPECT_NEAR(fit.center().x, 170.0, 0.5);
  EXPECT_NEAR(fit.center().y, 110.0, 0.5);
}

TEST(FitRigid, SignIsClockwiseInTheImage)
{
  // x right, y down: +x turning towards +y is a positive angle.
  const std::vector<cv::Point2d> from = { { 100, 100 }, { 200, 100 } };
  const std::vector<cv::Point2d> to = { { 100, 100 }, { 100 + 100 * std::cos(0.1), 100 + 100 * std::sin(0.1) } };
  EXPECT_NEAR(fitRigid(from, to).angle, 0.1, 1e-9);
}

TEST(FitRigid, OutliersAreRejected)
{
  std::vector<cv::Point2d> from, to;
  makeMotion(-12.0 * kDeg, cv::Point2d(150, 130), cv::Point2d(2, 1), 0.1, from, to);
  to[3] += cv::Point2d(15, -9);
  to[10] += cv::Point2d(-12, 14);
  const RigidFit fit = fitRigid(from, to, {}, 1.5);
  EXPECT_NEAR(fit.angle, -12.0 * kDeg, 0.1 * kDeg);
  EXPECT_EQ(fit.inliers, static_cast<int>(from.size()) - 2);
}

TEST(FitRigid, TooFewPointsIsInvalid)
{
  EXPECT_FALSE(fitRigid({ { 1, 1 } }, { { 2, 2 } }).valid);
  EXPECT_FALSE(fitRigid({}, {}).valid);
}

TEST(RigidAngleSigma, ResidualOverTheSpread)
{
  // Four points 10 px from their centroid: var = s^2 * 4 * 100 / (4 * 100)^2, s = the 0.1 px floor when exact.
  const std::vector<cv::Point2d> from = { { 10, 0 }, { -10, 0 }, { 0, 10 }, { 0, -10 } };
  std::vector<cv::Point2d> to;
  for (const auto& p : from)
    to.push_back(p + cv::Point2d(2, 1));
  const RigidFit exact = fitRigid(from, to);
  EXPECT_NEAR(rigidAngleSigma(from, {}, exact), 0.1 / 20.0, 1e-9);
  // One point off by 1 px: the residual grows and so does the sigma.
  to[0].y += 1.0;
  const RigidFit noisy = fitRigid(from, to, {}, 5.0);
  EXPECT_GT(noisy.residual, 0.1);
  EXPECT_NEAR(rigidAngleSigma(from, {}, noisy), noisy.residual / 20.0, 1e-3);
  EXPECT_TRUE(std::isinf(rigidAngleSigma({}, {}, RigidFit())));
}

TEST(FitCenter, PaperCenterWithinHalfAPixelAndWorksForVerticalMotion)
{
  std::vector<cv::Point2d> from, to;
  makeMotion(6.0 * kDeg, cv::Point2d(165, 125), cv::Point2d(0, 0), 0.05, from, to);
  const CenterFit c = fitCenter(from, to);
  ASSERT_TRUE(c.valid);
  EXPECT_NEAR(c.center.x, 165.0, 0.5);
  EXPECT_NEAR(c.center.y, 125.0, 0.5);
  // Markers straight left and right of the centre move vertically: the paper's division by (x0 - xt) fails.
  const std::vector<cv::Point2d> f = { { 100, 120 }, { 220, 120 }, { 160, 60 } };
  std::vector<cv::Point2d> t;
  for (const auto& p : f)
  {
    const cv::Point2d d = p - cv::Point2d(160, 120);
    t.emplace_back(160 + std::cos(0.1) * d.x - std::sin(0.1) * d.y, 120 + std::sin(0.1) * d.x + std::cos(0.1) * d.y);
  }
  const CenterFit v = fitCenter(f, t);
  ASSERT_TRUE(v.valid);
  EXPECT_NEAR(v.center.x, 160.0, 1e-6);
  EXPECT_NEAR(v.center.y, 120.0, 1e-6);
}

TEST(FitCenter, ParallelMotionIsTranslationNotRotation)
{
  std::vector<cv::Point2d> from, to;
  makeMotion(0.0, cv::Point2d(0, 0), cv::Point2d(4, 3), 0.02, from, to);
  EXPECT_FALSE(fitCenter(from, to).valid);
  const TranslationFit t = fitTranslation(from, to);
  EXPECT_NEAR(t.mean.x, 4.0, 0.05);
  EXPECT_NEAR(t.mean.y, 3.0, 0.05);
  EXPECT_GT(t.directionality, 0.9);
}

TEST(FitTranslation, RotationIsNotOneDirectional)
{
  std::vector<cv::Point2d> from, to;
  makeMotion(8.0 * kDeg, cv::Point2d(160, 120), cv::Point2d(0, 0), 0.0, from, to);
  EXPECT_LT(fitTranslation(from, to).directionality, 0.5);
  EXPECT_LT(fitTranslation(from, to).magnitude, 1e-6);
}

TEST(VoteAngle, MajorityDirectionAndConfidence)
{
  std::vector<cv::Point2d> from, to;
  makeMotion(-5.0 * kDeg, cv::Point2d(160, 120), cv::Point2d(0, 0), 0.05, from, to);
  const AngleVote v = voteAngle(from, to, cv::Point2d(160, 120));
  ASSERT_TRUE(v.valid);
  EXPECT_NEAR(v.angle, -5.0 * kDeg, 0.2 * kDeg);
  EXPECT_GT(v.confidence, 0.95);
  // Pure radial spreading: no consistent direction, a near-even split.
  std::vector<cv::Point2d> radial;
  for (const auto& p : from)
  {
    radial.push_back(p + 0.05 * (p - cv::Point2d(160, 120)));
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.05);
  for (auto& p : radial)
  {
    p += cv::Point2d(n(rng), n(rng));
  }
  EXPECT_LT(voteAngle(from, radial, cv::Point2d(160, 120)).confidence, 0.8);
}

TEST(Orientation, RegionAngleAndCentroidOfARotatedBar)
{
  for (double deg : { 0.0, 12.0, -25.0, 40.0 })
  {
    cv::Mat mask = cv::Mat::zeros(240, 320, CV_8U);
    const cv::RotatedRect bar(cv::Point2f(160, 120), cv::Size2f(200, 30), static_cast<float>(deg));
    cv::Point2f corners[4];
    bar.points(corners);
    std::vector<cv::Point> poly(corners, corners + 4);
    cv::fillConvexPoly(mask, poly, cv::Scalar(255));
    const Orientation o = regionOrientation(mask);
    EXPECT_NEAR(o.angle, deg * kDeg, 0.5 * kDeg) << deg;
    EXPECT_GT(o.elongation, 4.0);
    EXPECT_NEAR(o.centroid.x, 160.0, 0.5);
    EXPECT_NEAR(o.centroid.y, 120.0, 0.5);
  }
  EXPECT_FALSE(regionOrientation(cv::Mat()).valid);
}

TEST(WrapHalfTurn, AxesHaveAPeriodOfPi)
{
  EXPECT_NEAR(wrapHalfTurn(M_PI - 0.1), -0.1, 1e-12);
  EXPECT_NEAR(wrapHalfTurn(-M_PI / 2 - 0.1), M_PI / 2 - 0.1, 1e-12);
  EXPECT_NEAR(wrapHalfTurn(0.2), 0.2, 1e-12);
}
