// The pipeline on synthetic GelSight-like frames: states, angle, translation, pressing, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "rotation_detector/detector.h"
#include "synthetic_gel.h"

using namespace rotation_detector;
using namespace rotation_detector::test;

TEST(Detector, StatesThroughARotatingGrasp)
{
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 20, turning(0.5 * kDeg));
  EXPECT_EQ(r[1].state, State::kNoContact);
  EXPECT_EQ(r[4].state, State::kNoContact);
  EXPECT_TRUE(r[4].referenced);
  EXPECT_EQ(r[7].state, State::kContact);
  EXPECT_EQ(r[24].state, State::kStable);
  EXPECT_GT(r[24].contact_markers, 5);
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_EQ(r.back().method, Method::kMarkers);
  EXPECT_NEAR(r.back().angle, 10.0 * kDeg, 0.3 * kDeg);
  EXPECT_TRUE(r.back().unstable);
  EXPECT_GT(r.back().direction_confidence, 0.9);
  EXPECT_NEAR(r.back().center_of_rotation.x, 160.0, 3.0);
  EXPECT_NEAR(r.back().center_of_rotation.y, 120.0, 3.0);
  // Onset within two frames of the first 0.5 degree, and unstable only from 5 degrees on.
  int onset = -1, first_unstable = -1;
  for (size_t i = 25; i < r.size(); ++i)
  {
    if (onset < 0 && r[i].state == State::kRotating)
      onset = static_cast<int>(i) - 24;
    if (first_unstable < 0 && r[i].unstable)
      first_unstable = static_cast<int>(i) - 24;
  }
  EXPECT_LE(onset, 3);
  EXPECT_GE(first_unstable, 10);
  EXPECT_LE(first_unstable, 11);
  // A free gel's reference: not taken for a pressed one, never retaken while the contact is on.
  EXPECT_GT(r.back().reference_texture, 0.0);
  EXPECT_FALSE(r.back().reference_in_contact);
  EXPECT_EQ(r.back().reference_retakes, 0);
  EXPECT_GT(r.back().gel_texture, r.back().reference_texture);
}

TEST(Detector, CounterClockwiseRotationHasANegativeAngle)
{
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 12, turning(-0.5 * kDeg));
  EXPECT_NEAR(r.back().angle, -6.0 * kDeg, 0.3 * kDeg);
  EXPECT_TRUE(r.back().unstable);
}

TEST(Detector, PaperMethodAgrees)
{
  Gel gel;
  DetectorConfig c;
  c.estimator = Estimator::kPaper;
  RotationDetector d(c);
  const auto r = grasp(d, gel, 16, turning(0.5 * kDeg));
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_NEAR(r.back().angle, 8.0 * kDeg, 0.6 * kDeg);
}

TEST(Detector, TranslationIsNotRotation)
{
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 15,
                       [](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         a = 0;
                         s = cv::Point2d(0, 0.6 * k);
                         sp = 0;
                       });
  EXPECT_EQ(r.back().state, State::kTranslating);
  EXPECT_NEAR(r.back().translation.y, 9.0, 0.5);
  EXPECT_NEAR(r.back().angle, 0.0, 0.3 * kDeg);
  EXPECT_FALSE(r.back().unstable);
}

TEST(Detector, PressingIsNotRotation)
{
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 15,
                       [](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         a = 0;
                         s = {};
                         sp = 0.002 * k;
                       });
  for (const auto& x : r)
  {
    EXPECT_NE(x.state, State::kRotating);
    EXPECT_FALSE(x.unstable);
  }
}

TEST(Detector, LargerSensorAndGrid)
{
  Gel gel(640, 480, 10, 14);
  RotationDetector d;
  const auto r = grasp(d, gel, 20,
                       [](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         a = -0.4 * kDeg * k;
                         s = cv::Point2d(0.1 * k, 0.1 * k);
                         sp = 0;
                       });
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_NEAR(r.back().angle, -8.0 * kDeg, 0.3 * kDeg);
}

TEST(Detector, MarkersAndImprintAreFused)
{
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 16, turning(0.5 * kDeg));
  const Result& last = r.back();
  EXPECT_EQ(last.method, Method::kMarkers);
  EXPECT_GT(last.marker_sigma, 0.0);
  EXPECT_GT(last.imprint_sigma, 0.0);
  EXPECT_GT(last.imprint_quality, 0.9);
  EXPECT_NEAR(last.marker_angle, 8.0 * kDeg, 0.3 * kDeg);
  // Turning, the registration leaves the dots' pixels out: on this gel's flat, uniform imprint, whose dots sit on its
  // edges, it then reads ~0.5 deg over (0.0 with them). On the rendered grasps it removed a 2.4% under-read instead.
  EXPECT_NEAR(last.imprint_angle, 8.0 * kDeg, 0.7 * kDeg);
  // The reported angle lies between the two, nearer the one with the smaller sigma.
  const double lo = std::min(last.marker_angle, last.imprint_angle),
               hi = std::max(last.marker_angle, last.imprint_angle);
  EXPECT_GE(last.angle, lo - 1e-9);
  EXPECT_LE(last.angle, hi + 1e-9);
  const double nearer = last.marker_sigma < last.imprint_sigma ? last.marker_angle : last.imprint_angle;
  EXPECT_LE(std::abs(last.angle - nearer), 0.5 * (hi - lo) + 1e-9);
}

TEST(Detector, ImprintCarriesAThinContact)
{
  // A pen-like strip across the gel: one row of markers at most inside, the imprint's edges carry the angle.
  Gel gel;
  gel.setContact(0.1, 0.47, 0.8, 0.06);
  RotationDetector d;
  const auto r = grasp(d, gel, 14, turning(-0.5 * kDeg));
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_EQ(r.back().method, Method::kContour);
  EXPECT_NEAR(r.back().angle, -7.0 * kDeg, 0.3 * kDeg);
  EXPECT_TRUE(r.back().unstable);
}

TEST(Detector, AContourOnsetIsATurnFromWhereTheImprintSatStill)
{
  // The pen-like strip (the contour method), pressed 0.6 deg off the pose it then holds: the imprint's template, taken
  // at stable contact, sits 0.6 deg off every frame after it (as the registration of a small imprint can sit off a
  // template taken in one frame; this strip's reads 0.7). A wobble of 0.3 deg more (1.1 deg read from the template)
  // is no onset; a turn on from there is. Before, the onset came with the wobble: past the contour onset angle (1 deg).
  Gel gel;
  gel.setContact(0.1, 0.47, 0.8, 0.06);
  RotationDetector d;
  int f = 0;
  run(d, gel, f, 5, false);
  while (d.last().state != State::kStable && f < 60)
  {
    d.process(gel.frame(true, 0.6 * kDeg, {}, 0, f), f / 25.0);
    ++f;
  }
  ASSERT_EQ(d.last().state, State::kStable);
  for (const auto& x : run(d, gel, f, 12, true, 0.0))
    EXPECT_EQ(x.state, State::kStable) << "still, frame " << x.frame;
  for (const auto& x : run(d, gel, f, 8, true, -0.3 * kDeg))
  {
    EXPECT_EQ(x.state, State::kStable) << "the wobble, frame " << x.frame;
    EXPECT_EQ(x.method, Method::kContour);
  }
  for (int k = 1; k <= 14; ++k, ++f)
    d.process(gel.frame(true, (-0.3 - 0.5 * k) * kDeg, {}, 0, f), f / 25.0);
  // The angle is the turn from the template, as measured: its 0.8 deg offset stays in it.
  EXPECT_EQ(d.last().state, State::kRotating);
  EXPECT_NEAR(d.last().angle, -7.9 * kDeg, 0.5 * kDeg);
  EXPECT_TRUE(d.last().unstable);
}

TEST(Detector, RotationalSlipFollowsTheImprint)
{
  // The gel saturates: its dots turn by a third of the object's angle, the imprint by all of it.
  Gel gel;
  gel.dot_share = 1.0 / 3.0;
  RotationDetector d;
  const auto r = grasp(d, gel, 20, turning(0.6 * kDeg));
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_EQ(r.back().method, Method::kContour);
  EXPECT_NEAR(r.back().marker_angle, 4.0 * kDeg, 0.3 * kDeg);
  // The dots' masks inside the imprint turn with the gel and pull the registration back a little (~5% here).
  EXPECT_NEAR(r.back().angle, 12.0 * kDeg, 1.0 * kDeg);
}

TEST(Detector, AfterRotationalSlipALostImprintDoesNotFallBackOnTheGel)
{
  // The same slip to 12 deg, then the object jumps to 32 deg in one frame, further than it can turn (a registration
  // refused, as one lost on a deforming mat): the gel's dots, at a third of it (10.7 deg), measure the gel the object
  // has slipped past, not the object. The angle measured on the object stands; before, the markers' was reported.
  Gel gel;
  gel.dot_share = 1.0 / 3.0;
  RotationDetector d;
  const auto r = grasp(d, gel, 26, turningThenJumping(0.6 * kDeg, 20, 32.0 * kDeg));
  const Result& x = r.back();
  EXPECT_NEAR(x.marker_angle, 32.0 / 3.0 * kDeg, 0.5 * kDeg);
  EXPECT_EQ(x.imprint_quality, 0.0);  // not registered
  EXPECT_EQ(x.state, State::kRotating);
  EXPECT_NEAR(x.angle, r[r.size() - 7].angle, 1e-9);
  EXPECT_NEAR(x.angle, 12.0 * kDeg, 1.0 * kDeg);
  EXPECT_TRUE(x.unstable);
}

namespace
{
/// A small contact with three markers in it (the contour method's), turned by @p step (rad) more each frame for 20
/// frames.
std::vector<Result> smallContactTurning(RotationDetector& d, Gel& gel, double step)
{
  gel.scaleContact(0.55);
  return grasp(d, gel, 20, turning(step));
}

/// @p x is measured by @p method, ROTATING at @p deg +- @p tolerance, and unstable.
void expectTurnReported(const Result& x, Method method, double deg, double tolerance)
{
  EXPECT_EQ(x.method, method);
  EXPECT_EQ(x.state, State::kRotating);
  EXPECT_NEAR(x.angle, deg * kDeg, tolerance * kDeg);
  EXPECT_TRUE(x.unstable);
}
}  // namespace

TEST(Detector, SlipUnderAContactOfAFewMarkersIsFollowed)
{
  // A small, faint contact with three markers in it: the contour method. The gel saturates (its dots turn by a sixth
  // of the object's angle, 2 deg) while the object turns on to 12 deg: the object's turn is reported, and raises
  // `unstable`. (This gel's imprint is a crisp rectangle, which the registration follows with the dots in it too; on
  // the rendered grasps they held it at the gel's angle until they were left out from the gel's first turn.)
  Gel gel;
  gel.dot_share = 1.0 / 6.0;
  gel.imprint_lift = 12;
  RotationDetector d;
  expectTurnReported(smallContactTurning(d, gel, 0.6 * kDeg).back(), Method::kContour, 12.0, 1.5);
}

TEST(Detector, AFewMarkersMeasureTheTurnWhereTheImprintIsRefused)
{
  // A small contact, three markers inside (the contour method), gel and object turning together to 8 deg, and an
  // imprint registration that is refused in every frame (a rate limit no turn passes, as a registration that keeps
  // jumping between minima would be): the markers measure the turn. Before, nothing was measured: the angle stayed
  // at the last registration's, and the grasp was never reported unstable.
  Gel gel;
  RotationDetector d;
  DetectorConfig c;
  c.imprint_max_rate = 1e-4;
  d.setConfig(c);
  const Result x = smallContactTurning(d, gel, 0.4 * kDeg).back();
  EXPECT_EQ(x.contact_markers, 3);
  expectTurnReported(x, Method::kMarkers, 8.0, 1.0);
}

TEST(Detector, AnImprintTurningFromStillMarkersIsNotRotationalSlip)
{
  // A small contact, three markers inside, which do not turn; its imprint turns to 6 deg (an outline moving over the
  // gel, or the registration's noise on a contact this small), then jumps to 40 deg (refused). Rotational slip starts
  // from a gel whose twist has saturated: from still markers it is not declared, and so where the imprint is lost the
  // markers measure again. Before, slip was latched from a gel that had barely turned, and the imprint's last angle
  // stood for the rest of the contact. (The 6 deg it read, the imprint alone where the two disagree, stay unstable.)
  Gel gel;
  gel.dot_share = 0.0;
  RotationDetector d;
  gel.scaleContact(0.55);
  const auto r = grasp(d, gel, 24, turningThenJumping(0.4 * kDeg, 15, 40.0 * kDeg));
  const Result& x = r.back();
  EXPECT_EQ(x.contact_markers, 3);
  EXPECT_EQ(x.imprint_quality, 0.0);  // not registered
  EXPECT_EQ(x.method, Method::kMarkers);
  EXPECT_NEAR(x.angle, 0.0, 0.5 * kDeg);
}

TEST(Detector, AFewMarkersAndTheImprintAgreeingAreFused)
{
  // The same contact turning with the gel, its imprint registered: both measure the turn, and the angle reported is
  // their inverse-variance mean (between the two, the markers' fit reported beside it).
  Gel gel;
  RotationDetector d;
  const Result x = smallContactTurning(d, gel, 0.4 * kDeg).back();
  EXPECT_EQ(x.method, Method::kContour);
  EXPECT_GT(x.marker_sigma, 0.0);
  EXPECT_NEAR(x.marker_angle, 8.0 * kDeg, 1.0 * kDeg);
  EXPECT_GE(x.angle, std::min(x.marker_angle, x.imprint_angle) - 1e-9);
  EXPECT_LE(x.angle, std::max(x.marker_angle, x.imprint_angle) + 1e-9);
  const double wm = 1.0 / (x.marker_sigma * x.marker_sigma), wi = 1.0 / (x.imprint_sigma * x.imprint_sigma);
  EXPECT_NEAR(x.angle, (wm * x.marker_angle + wi * x.imprint_angle) / (wm + wi), 1e-9);
  EXPECT_NEAR(x.angle, 8.0 * kDeg, 1.0 * kDeg);
}

TEST(Detector, AnOutlineMovingOverTheGelIsNotRotationalSlip)
{
  // The object (and the gel's dots with it) turns 3 deg; its outline moves on by 0.8 spacings across the gel, as a
  // mat peeling off, without turning (a rigid object's outline turns only with it): no slip, the dots' angle.
  Gel gel;
  RotationDetector d;
  const double spacing = 320 / 9.5;
  const auto r = grasp(d, gel, 30,
                       [&](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         a = 3.0 * kDeg * std::min(1.0, k / 10.0);
                         gel.outline_shift = cv::Point2d(0.0, 0.8 * spacing * std::min(1.0, k / 20.0));
                         s = {};
                         sp = 0;
                       });
  EXPECT_EQ(r.back().method, Method::kMarkers);
  EXPECT_NEAR(r.back().angle, 3.0 * kDeg, 0.5 * kDeg);
  for (const Result& x : r)
  {
    EXPECT_FALSE(x.unstable) << "frame " << x.frame << " at " << x.angle / kDeg << " deg";
  }
}

TEST(Detector, AnImprintTurningAboutAPointOffTheContactIsRotationalSlip)
{
  // The mat's edge sweeping across the gel (the real wooden_mat recordings): the object turns on 9 deg beyond the
  // dots about a point 3 spacings below the contact's centre, so its outline also moves. It is the object turning.
  Gel gel;
  RotationDetector d;
  const cv::Point2d pivot(0.0, 3.0 * 320 / 9.5);  // from the contact's centre
  const auto r = grasp(d, gel, 30,
                       [&](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         a = 3.0 * kDeg * std::min(1.0, k / 10.0);
                         gel.outline_turn = 9.0 * kDeg * std::min(1.0, k / 20.0);
                         // The outline's centre turned about the pivot.
                         gel.outline_shift = pivot - turned(pivot, gel.outline_turn);
                         s = {};
                         sp = 0;
                       });
  EXPECT_EQ(r.back().method, Method::kContour);
  EXPECT_NEAR(r.back().angle, 12.0 * kDeg, 1.0 * kDeg);
  EXPECT_TRUE(r.back().unstable);
}

TEST(Detector, BadInputIsReportedAndDropped)
{
  Gel gel;
  RotationDetector d;
  for (int i = 0; i < 6; ++i)
    d.process(gel.frame(false, 0, {}, 0, i), i * 0.04);
  const Result before = d.last();
  EXPECT_EQ(d.process(cv::Mat(), 1.0).error, InputError::kEmpty);
  EXPECT_EQ(d.process(cv::Mat(240, 320, CV_16UC3, cv::Scalar(100, 100, 100)), 1.0).error, InputError::kBadType);
  EXPECT_EQ(d.process(cv::Mat(240, 320, CV_8UC2, cv::Scalar(100, 100)), 1.0).error, InputError::kBadType);
  EXPECT_EQ(d.process(cv::Mat::zeros(240, 320, CV_8UC3), 1.0).error, InputError::kBlack);
  EXPECT_EQ(d.process(cv::Mat(240, 320, CV_8UC3, cv::Scalar(255, 255, 255)), 1.0).error, InputError::kSaturated);
  EXPECT_EQ(d.last().frame, before.frame);
  EXPECT_EQ(d.last().state, State::kNoContact);
  // Gray input works.
  cv::Mat gray;
  cv::cvtColor(gel.frame(false), gray, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(d.process(gray, 1.1).error, InputError::kNone);
}

TEST(Detector, SizeChangeTakesANewReference)
{
  Gel small, large(640, 480, 10, 14);
  RotationDetector d;
  for (int i = 0; i < 6; ++i)
    d.process(small.frame(false, 0, {}, 0, i), i * 0.04);
  const Result r = d.process(large.frame(false), 1.0);
  EXPECT_TRUE(r.rereferenced);
  EXPECT_FALSE(r.unstable);
  EXPECT_EQ(r.state, State::kNoContact);
  for (int i = 0; i < 5; ++i)
    d.process(large.frame(false, 0, {}, 0, i), 1.0 + i * 0.04);
  EXPECT_TRUE(d.last().referenced);
  EXPECT_GT(d.last().markers_tracked, 100);
}

TEST(Detector, ResetForgetsTheUnstableLatch)
{
  Gel gel;
  RotationDetector d;
  grasp(d, gel, 14, turning(0.5 * kDeg));
  EXPECT_TRUE(d.last().unstable);
  d.reset();
  const Result r = d.process(gel.frame(false), 5.0);
  EXPECT_FALSE(r.unstable);
  EXPECT_EQ(r.state, State::kNoContact);
}

// Issue 12: a mono8 frame was kept as a view (gray_ = image) of the caller's buffer, the ROS message borrowed by
// toCvShare; the next bgr8 frame of the same size was converted into that memory (heap-use-after-free under
// AddressSanitizer, a SIGSEGV in the nodelet). The detector must never write to, or keep, the caller's pixels.
TEST(Detector, Mono8ThenBgr8DoesNotWriteIntoTheCallersBuffer)
{
  Gel gel;
  RotationDetector d;
  std::vector<cv::Mat> borrowed;
  for (int i = 0; i < 6; ++i)
  {
    cv::Mat gray;
    cv::cvtColor(gel.frame(false, 0, {}, 0, i), gray, cv::COLOR_BGR2GRAY);
    ASSERT_EQ(d.process(gray, i * 0.04).error, InputError::kNone);
    borrowed.push_back(gray);
  }
  const cv::Mat before = borrowed.back().clone();
  ASSERT_EQ(d.process(gel.frame(false, 0, {}, 0, 99), 0.3).error, InputError::kNone);
  EXPECT_EQ(cv::norm(borrowed.back(), before, cv::NORM_INF), 0.0) << "the detector wrote into the caller's image";
}

// The same sequence with the caller's buffers freed after every call, as a nodelet's message is: AddressSanitizer
// reports any later access (make sanitize); without it, the results must equal those of a detector fed copies.
TEST(Detector, ResultsDoNotDependOnTheCallersBufferAfterTheCall)
{
  Gel gel;
  RotationDetector borrowed, owned;
  auto same = [](const Result& a, const Result& b)
  {
    return a.error == b.error && a.state == b.state && a.markers_tracked == b.markers_tracked &&
           a.contact_area == b.contact_area && a.angle == b.angle && a.referenced == b.referenced;
  };
  for (int i = 0; i < 40; ++i)
  {
    const bool touching = i >= 12;
    const cv::Mat bgr = gel.frame(touching, touching ? 0.3 * kDeg * std::max(0, i - 30) : 0.0, {}, 0, i);
    cv::Mat image = bgr;
    if (i % 3 != 2)
      cv::cvtColor(bgr, image, cv::COLOR_BGR2GRAY);
    // A message-like buffer that the Mat only borrows; it is scribbled over and freed right after the call.
    auto buffer = std::make_unique<std::vector<uint8_t>>(image.total() * image.elemSize());
    std::memcpy(buffer->data(), image.data, buffer->size());
    const cv::Mat view(image.rows, image.cols, image.type(), buffer->data());
    const Result a = borrowed.process(view, i * 0.04);
    std::fill(buffer->begin(), buffer->end(), 0);
    buffer.reset();
    const Result b = owned.process(image.clone(), i * 0.04);
    EXPECT_TRUE(same(a, b)) << "frame " << i;
  }
}

// Issue 12: random-pixel frames right after a reset made a reference of ~2400 "markers"; the real rotation that
// followed was never seen. The reference is validated and retaken from the next clean frames.
TEST(Detector, NoiseRightAfterAResetDoesNotBlindTheAttempt)
{
  Gel gel;
  RotationDetector d;
  grasp(d, gel, 4,
        [](int, double& a, cv::Point2d& s, double& sp)
        {
          a = 0;
          s = {};
          sp = 0;
        });
  const int grid = static_cast<int>(d.tracks().size());
  ASSERT_GE(grid, 40);
  d.reset();
  cv::Mat noise(240, 320, CV_8UC3);
  for (int i = 0; i < 4; ++i)
  {
    cv::randu(noise, 0, 256);
    const Result r = d.process(noise, 10.0 + i * 0.04);
    EXPECT_EQ(r.error, InputError::kNone);
    EXPECT_EQ(r.state, State::kNoContact) << "no contact, let alone a stable one, without a reference";
    EXPECT_FALSE(r.referenced) << "frame " << i << ": a reference of " << d.tracks().size() << " markers";
    EXPECT_EQ(r.markers_tracked, 0);
  }
  EXPECT_NE(d.last().reference_error, ReferenceError::kNone);
  EXPECT_FALSE(d.last().reference_detail.empty());
  const auto r = grasp(d, gel, 20, turning(-0.5 * kDeg));
  EXPECT_EQ(static_cast<int>(d.tracks().size()), grid);
  EXPECT_EQ(r.back().reference_error, ReferenceError::kNone);
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_NEAR(r.back().angle, -10.0 * kDeg, 0.3 * kDeg);
  EXPECT_TRUE(r.back().unstable);
}

TEST(Detector, AFrozenNoiseFrameIsNotAGrid)
{
  // The same random frame three times: still, so only the grid check can refuse it.
  Gel gel;
  RotationDetector d;
  cv::Mat noise(240, 320, CV_8UC3);
  cv::randu(noise, 0, 256);
  for (int i = 0; i < 3; ++i)
    d.process(noise, i * 0.04);
  EXPECT_FALSE(d.last().referenced);
  EXPECT_EQ(d.last().reference_error, ReferenceError::kNotAGrid) << d.last().reference_detail;
  EXPECT_EQ(d.last().reference_refusals, 1);
  for (int i = 0; i < 3; ++i)
    d.process(gel.frame(false, 0, {}, 0, i), 1.0 + i * 0.04);
  EXPECT_TRUE(d.last().referenced);
  EXPECT_EQ(d.last().reference_error, ReferenceError::kNone);
  EXPECT_EQ(d.tracks().size(), 63u);
}

TEST(Detector, AnotherGridIsRefusedUntilItRepeats)
{
  Gel gel, denser(320, 240, 12, 16);
  DetectorConfig c;
  RotationDetector d(c);
  for (int i = 0; i < 4; ++i)
    d.process(gel.frame(false, 0, {}, 0, i), i * 0.04);
  ASSERT_EQ(d.tracks().size(), 63u);
  d.reset();
  // Refused reference_retries - 1 times (3 frames each), then taken as the new grid.
  for (int i = 0; i < 3 * (c.reference_retries - 1); ++i)
  {
    const Result r = d.process(denser.frame(false, 0, {}, 0, i), 1.0 + i * 0.04);
    EXPECT_FALSE(r.referenced) << i;
    if (i % 3 == 2)
    {
      EXPECT_EQ(r.reference_error, ReferenceError::kGridChanged) << r.reference_detail;
      EXPECT_NE(r.reference_detail.find("the grid learnt before: 63"), std::string::npos) << r.reference_detail;
    }
  }
  for (int i = 0; i < 3; ++i)
    d.process(denser.frame(false, 0, {}, 0, 50 + i), 2.0 + i * 0.04);
  EXPECT_TRUE(d.last().referenced);
  EXPECT_EQ(d.tracks().size(), 192u);
}

TEST(Detector, TheConfiguredGridIsEnforced)
{
  Gel gel;
  DetectorConfig c;
  c.expected_markers = 140;
  RotationDetector d(c);
  for (int i = 0; i < 9; ++i)
    d.process(gel.frame(false, 0, {}, 0, i), i * 0.04);
  EXPECT_FALSE(d.last().referenced);
  EXPECT_EQ(d.last().reference_error, ReferenceError::kGridMismatch);
  EXPECT_EQ(d.last().reference_refusals, 3);
  EXPECT_NE(d.last().reference_detail.find("63 dots"), std::string::npos) << d.last().reference_detail;
  c.expected_markers = 63;
  d.setConfig(c);
  for (int i = 0; i < 3; ++i)
    d.process(gel.frame(false, 0, {}, 0, 20 + i), 1.0 + i * 0.04);
  EXPECT_TRUE(d.last().referenced);
}

TEST(Config, BadValuesAreNamed)
{
  DetectorConfig c;
  c.soft_stable_frames = 40;
  EXPECT_NE(c.validate().find("stable"), std::string::npos);
  EXPECT_THROW(RotationDetector{ c }, std::invalid_argument);
  c = DetectorConfig();
  c.onset_angle = 10 * kDeg;
  EXPECT_NE(c.validate().find("onset_angle"), std::string::npos);
  c = DetectorConfig();
  c.reference_max_spread = -1;
  EXPECT_NE(c.validate().find("reference_max_spread"), std::string::npos);
  c = DetectorConfig();
  c.expected_markers = -3;
  EXPECT_NE(c.validate().find("expected_markers"), std::string::npos);
  c = DetectorConfig();
  c.slip_sigmas = std::nan("");
  EXPECT_NE(c.validate().find("slip_sigmas"), std::string::npos);
  EXPECT_EQ(DetectorConfig().validate(), "");
}

TEST(Detector, ResetAfterAContactLostInAStreamGapStartsFresh)
{
  // Issue 12's fault matrix: the stream stops while the gel holds a turning object, the object is let go while no
  // frames come, the stream comes back on a free gel, then ~reset before the next grasp. From there the detector
  // must answer exactly as a new one (the false stable and the spurious rotation seen there came from the regrasp
  // server reading frames from before the reset, not from state left in here).
  Gel gel;
  // One grasp's frames (the Gel's noise comes from OpenCV's global generator: render them once, feed both).
  std::vector<cv::Mat> frames;
  for (int f = 0; f < 5; ++f)
    frames.push_back(gel.frame(false, 0, {}, 0, f));
  for (int f = 0; f < 20; ++f)
    frames.push_back(gel.frame(true, 0, {}, 0, f));
  for (int k = 1; k <= 14; ++k)
    frames.push_back(gel.frame(true, 0.5 * kDeg * k));
  RotationDetector used, fresh;
  for (size_t i = 0; i < frames.size(); ++i)
    used.process(frames[i], i * 0.04);
  ASSERT_EQ(used.last().state, State::kRotating);
  // The gap: no frames; then the gel is free again.
  for (int i = 0; i < 5; ++i)
    used.process(gel.frame(false), 10.0 + i * 0.04);
  used.reset();
  for (size_t i = 0; i < frames.size(); ++i)
  {
    const Result a = used.process(frames[i], 20.0 + i * 0.04), b = fresh.process(frames[i], 20.0 + i * 0.04);
    EXPECT_EQ(a.state, b.state) << "frame " << i;
    EXPECT_EQ(a.angle, b.angle) << "frame " << i;
    EXPECT_EQ(a.contact_area, b.contact_area) << "frame " << i;
    EXPECT_EQ(a.unstable, b.unstable) << "frame " << i;
  }
  EXPECT_EQ(used.last().state, State::kRotating);
  EXPECT_TRUE(used.last().unstable);
}

TEST(Detector, AContactBeingLostIsNotARotation)
{
  // Stable, turning 1 deg; then the contact shrinks to a sixteenth of its area (release, lift-off) while what is
  // left of it twists by 20 deg, and is gone.
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 30,
                       [&gel](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         const double shrink = k <= 12 ? 1.0 : std::max(0.25, 1.0 - 0.1 * (k - 12));
                         gel.scaleContact(shrink);
                         a = (k <= 12 ? 1.0 : 1.0 + 19.0 * (1.0 - shrink) / 0.75) * kDeg;
                         s = {};
                         sp = 0;
                       });
  const size_t stable = 24;
  ASSERT_EQ(r[stable + 12].state, State::kRotating);
  EXPECT_NEAR(r[stable + 12].angle, 1.0 * kDeg, 0.3 * kDeg);
  int losing = -1;
  for (size_t i = stable + 13; i < r.size(); ++i)
  {
    EXPECT_FALSE(r[i].unstable) << "frame " << i << " " << toString(r[i].state) << " " << r[i].angle / kDeg;
    if (losing < 0 && r[i].state == State::kLosingContact)
      losing = static_cast<int>(i);
    // Held at the last measured frame's angle (under the threshold), whatever the leaving contact shows.
    if (losing >= 0)
    {
      EXPECT_EQ(r[i].angle, r[losing - 1].angle) << "frame " << i;
    }
  }
  ASSERT_GE(losing, 0);
  EXPECT_LT(std::abs(r[losing - 1].angle), 5.0 * kDeg);
  EXPECT_EQ(r.back().state, State::kLosingContact);
  // The contact gone: NO_CONTACT, nothing latched.
  for (int i = 0; i < 5; ++i)
    d.process(gel.frame(false, 0, {}, 0, 100 + i), (100 + i) / 25.0);
  EXPECT_EQ(d.last().state, State::kNoContact);
  EXPECT_FALSE(d.last().unstable);
}

TEST(Detector, AContactThatComesBackIsMeasuredAgain)
{
  Gel gel;
  RotationDetector d;
  // A dip to a third of the area for three frames, then the whole contact again, turning on to 8 deg.
  const auto r = grasp(d, gel, 24,
                       [&gel](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         const double shrink = k >= 6 && k < 9 ? 0.55 : 1.0;
                         gel.scaleContact(shrink);
                         a = (k < 9 ? 0.2 * k : 1.6 + 0.4 * (k - 8)) * kDeg;
                         s = {};
                         sp = 0;
                       });
  bool losing = false;
  for (const auto& x : r)
    losing = losing || x.state == State::kLosingContact;
  EXPECT_TRUE(losing);
  EXPECT_EQ(r.back().state, State::kRotating);
  EXPECT_NEAR(r.back().angle, 8.0 * kDeg, 0.4 * kDeg);
  EXPECT_TRUE(r.back().unstable);
}

TEST(Detector, OneFramePastTheThresholdIsNotUnstable)
{
  // Turning to 1 deg, then jolts as a contact being let go reads them: one frame at 7 deg, and later +6 then -6 deg
  // (one frame each way; a contact of 3 x 2 spacings, so that the markers follow the 12 deg between them); back to
  // 1 deg after each.
  const auto jolts = [](int k, double& a, cv::Point2d& s, double& sp)
  {
    a = (k == 10 ? 7.0 : k == 14 ? 6.0 : k == 15 ? -6.0 : 0.2 * std::min(k, 5)) * kDeg;
    s = {};
    sp = 0;
  };
  for (const int frames : { 2, 1 })
  {
    Gel gel;
    gel.setContact(0.3, 0.3, 0.4, 0.4);
    DetectorConfig config;
    config.unstable_frames = frames;
    RotationDetector d(config);
    const auto r = grasp(d, gel, 20, jolts);
    ASSERT_EQ(r[24 + 10].state, State::kRotating);
    EXPECT_NEAR(r[24 + 10].angle, 7.0 * kDeg, 0.5 * kDeg);
    EXPECT_NEAR(r[24 + 14].angle, 6.0 * kDeg, 0.5 * kDeg);
    EXPECT_NEAR(r[24 + 15].angle, -6.0 * kDeg, 0.5 * kDeg);
    EXPECT_NEAR(r.back().angle, 1.0 * kDeg, 0.3 * kDeg);
    // One frame is enough only when configured so.
    EXPECT_EQ(r.back().unstable, frames == 1) << "unstable_frames " << frames;
  }
}

TEST(Detector, AContactWhoseMarkersDoNotMoveAsOneBodyDoesNotRaiseUnstable)
{
  // Turning to 1 deg, then for three frames the imprint at 7 deg while the dots inside scatter (the real Minis'
  // contacts read so before they are lost: the markers' rigid fit 2.2-5.5 deg uncertain); back to 1 deg.
  for (const double sigma : { 2.0, 0.0 })
  {
    Gel gel;
    gel.setContact(0.3, 0.3, 0.4, 0.4);
    DetectorConfig config;
    config.unstable_marker_sigma = sigma * kDeg;
    RotationDetector d(config);
    const auto r = grasp(d, gel, 20,
                         [&gel](int k, double& a, cv::Point2d& s, double& sp)
                         {
                           const bool scattered = k >= 10 && k < 13;
                           gel.dot_jitter = scattered ? 4.0 : 0.0;
                           a = (scattered ? 7.0 : 0.2 * std::min(k, 5)) * kDeg;
                           s = {};
                           sp = 0;
                         });
    for (int k = 10; k < 13; ++k)
    {
      // Measured and reported as it is: only unstable waits for markers that move together.
      ASSERT_EQ(r[24 + k].state, State::kRotating) << "frame " << k;
      EXPECT_NEAR(r[24 + k].angle, 7.0 * kDeg, 0.5 * kDeg) << "frame " << k;
      EXPECT_GE(r[24 + k].contact_markers, 3) << "frame " << k;
      EXPECT_GT(r[24 + k].marker_sigma, 2.0 * kDeg) << "frame " << k;
    }
    EXPECT_EQ(r.back().unstable, sigma == 0.0) << "unstable_marker_sigma " << sigma;
  }
}

TEST(Detector, AFrameWithNothingMeasuredDoesNotCountTowardsUnstable)
{
  // The pen-like strip (the contour method) turns to 4 deg, then one frame reads 5.5 deg, past the threshold. In the
  // next the imprint jumps to 15 deg, further than it can turn (imprint_max_rate 30 deg/s: its registration refused,
  // nothing measured), and the 5.5 deg are held; then it reads 4.5 deg. One measurement past the threshold is not
  // unstable_frames (2) of them: before, the held frame counted as the second. With a second frame measured at 5.5
  // deg instead of the jump, it is unstable.
  for (const bool jump : { true, false })
  {
    Gel gel;
    gel.setContact(0.1, 0.47, 0.8, 0.06);
    DetectorConfig config;
    config.imprint_max_rate = 30.0 * kDeg;
    RotationDetector d(config);
    const auto r = grasp(d, gel, 24,
                         [jump](int k, double& a, cv::Point2d& s, double& sp)
                         {
                           a = (k <= 16 ? 0.25 * k : k == 17 ? 5.5 : k == 18 ? (jump ? 15.0 : 5.5) : 4.5) * kDeg;
                           s = {};
                           sp = 0;
                         });
    const Result &first = r[24 + 17], &second = r[24 + 18];
    ASSERT_EQ(first.state, State::kRotating);
    EXPECT_EQ(first.method, Method::kContour);
    EXPECT_GE(first.angle, 5.0 * kDeg);
    ASSERT_EQ(second.state, State::kRotating);
    EXPECT_EQ(second.method, jump ? Method::kNone : Method::kContour);
    EXPECT_GE(second.angle, 5.0 * kDeg);
    EXPECT_LT(r.back().angle, 5.0 * kDeg);
    EXPECT_EQ(r.back().unstable, !jump) << (jump ? "one measured frame past the threshold" : "two");
  }
}

TEST(Detector, FewMarkersThatTurnedWhereTheImprintDidNotAreNotTakenAloneWhenItIsLost)
{
  // A small contact of a few markers (the contour method): the markers turn by 0.4 deg a frame while the imprint
  // stays (astray: a contact sliding out drags its rim markers), then the imprint jumps 40 deg, further than it can
  // turn, and its registration is refused for the last 3 frames. The markers, which the frame before had turned
  // where the imprint did not, are not taken alone: nothing is measured, no rotation. Turning with the imprint
  // instead (the same markers, the imprint with them), they are.
  for (const bool astray : { true, false })
  {
    Gel gel;
    gel.setContact(0.44, 0.42, 0.22, 0.29);
    RotationDetector d;
    const int lost_from = 13, n = 15;
    const auto r = grasp(d, gel, n,
                         [&gel, astray](int k, double& a, cv::Point2d& s, double& sp)
                         {
                           a = 0.4 * std::min(k, lost_from - 1) * kDeg;
                           gel.outline_turn = (astray ? -a : 0.0) + (k >= lost_from ? 40.0 * kDeg : 0.0);
                           s = {};
                           sp = 0;
                         });
    const Result& before = r[25 + lost_from - 2];
    ASSERT_EQ(before.method, Method::kContour);
    ASSERT_GE(before.contact_markers, 3);
    if (astray)
    {
      EXPECT_NEAR(before.marker_angle, 4.4 * kDeg, 1.0 * kDeg);
      EXPECT_NEAR(before.imprint_angle, 0.0, 1.0 * kDeg);
    }
    for (int k = lost_from; k <= n; ++k)
    {
      const Result& lost = r[24 + k];
      EXPECT_EQ(lost.method, astray ? Method::kNone : Method::kMarkers) << "frame " << k;
      if (astray)
      {
        EXPECT_NE(lost.state, State::kRotating) << "frame " << k;
      }
    }
  }
}

TEST(Detector, AContactThatGrowsPastItsLargestInAJumpIsANewContact)
{
  // Stable on the whole contact, turning to 1 deg while it shrinks to 0.8 of its size (0.64 of its area, in steps
  // under loss_area_rate); then in one frame 1.05 of its size (1.1 x its largest area, 1.7 x the last): more of the
  // object pressed in, not the imprint that was registered.
  Gel gel;
  RotationDetector d;
  const auto r = grasp(d, gel, 40,
                       [&gel](int k, double& a, cv::Point2d& s, double& sp)
                       {
                         gel.scaleContact(k <= 5 ? 1.0 - 0.04 * k : 1.05);
                         a = 0.2 * std::min(k, 5) * kDeg;
                         s = {};
                         sp = 0;
                       });
  int jump = -1;
  for (size_t i = 25; i < r.size(); ++i)
  {
    EXPECT_FALSE(r[i].unstable) << "frame " << i;
    if (jump < 0 && r[i].state == State::kLosingContact)
      jump = static_cast<int>(i);
  }
  ASSERT_EQ(jump, 24 + 6) << "the jump is the sixth frame of the motion";
  EXPECT_EQ(r[jump - 1].state, State::kRotating);
  EXPECT_EQ(r[jump + 1].state, State::kContact) << toString(r[jump + 1].state);
  // The new contact settles and is measured from its own stable frame: no turn.
  EXPECT_EQ(r.back().state, State::kStable) << toString(r.back().state);
  EXPECT_NEAR(r.back().angle, 0.0, 0.3 * kDeg);
}

TEST(Detector, AReferenceTakenInContactIsRetakenWhenTheGelComesFree)
{
  Gel gel;
  RotationDetector d;
  int f = 0;
  // The recording starts pressed: the reference holds the contact, and says so.
  const auto pressed = run(d, gel, f, 20, true);
  EXPECT_TRUE(pressed.back().referenced);
  EXPECT_TRUE(pressed.back().reference_in_contact) << pressed.back().reference_texture;
  EXPECT_EQ(pressed.back().state, State::kNoContact);  // nothing changes against a pressed reference
  // The gel comes free: retaken once, never a rotation, NO_CONTACT against the new (free) reference.
  const auto freed = run(d, gel, f, 30, false);
  EXPECT_EQ(freed.back().reference_retakes, 1) << freed.back().reference_note;
  EXPECT_NE(freed.back().reference_note.find("the gel came free"), std::string::npos);
  EXPECT_TRUE(freed.back().referenced);
  EXPECT_FALSE(freed.back().reference_in_contact) << freed.back().reference_texture;
  EXPECT_LT(freed.back().reference_texture, 0.5 * pressed.back().reference_texture);
  for (const auto& r : freed)
    EXPECT_NE(r.state, State::kRotating);
  for (size_t i = 10; i < freed.size(); ++i)
    EXPECT_EQ(freed[i].state, State::kNoContact) << "free frame " << i;
  // A grasp after it is measured against the free gel.
  run(d, gel, f, 20, true);
  std::vector<Result> turned;
  for (int k = 1; k <= 20; ++k)
    turned = run(d, gel, f, 1, true, 0.5 * kDeg * k);
  EXPECT_EQ(turned.back().state, State::kRotating);
  EXPECT_NEAR(turned.back().angle, 10.0 * kDeg, 0.3 * kDeg);
  EXPECT_TRUE(turned.back().unstable);
  EXPECT_EQ(turned.back().reference_retakes, 1);
}

TEST(Detector, WithoutTheRetakeAFreedGelReadsAsContact)
{
  // What the retake prevents: against the pressed reference, the free gel is a "contact" that never ends.
  Gel gel;
  DetectorConfig config;
  config.free_gel_ratio = 0.0;
  RotationDetector d(config);
  int f = 0;
  run(d, gel, f, 20, true);
  const auto freed = run(d, gel, f, 30, false);
  EXPECT_EQ(freed.back().reference_retakes, 0);
  EXPECT_NE(freed.back().state, State::kNoContact);
}

TEST(Detector, AResetWhileTouchingRetakesTheReferenceOnceFree)
{
  Gel gel;
  RotationDetector d;
  int f = 0;
  run(d, gel, f, 10, false);
  run(d, gel, f, 20, true);
  d.reset();  // a new goal while the object is still held
  run(d, gel, f, 10, true);
  const auto freed = run(d, gel, f, 30, false);
  EXPECT_EQ(freed.back().reference_retakes, 1);
  EXPECT_EQ(freed.back().state, State::kNoContact);
  EXPECT_FALSE(freed.back().reference_in_contact);
}

TEST(Detector, TheEdgeDirectionFollowsTheImprint)
{
  Gel gel;
  gel.setContact(0.1, 0.4, 0.8, 0.2);  // a strip: its long edges give the direction
  RotationDetector d;
  // The imprint (and the dots) turn to +12 deg; the edges' direction turns with it, in the angle's sign.
  const auto r = grasp(d, gel, 24, turning(0.5 * kDeg));
  // It under-reads by ~1.6 deg here: the grid's dots, masked out of the map, cut the strip's edges where they do not
  // turn.
  EXPECT_GT(r.back().edge_coherence, 0.6);
  EXPECT_NEAR(r.back().edge_angle, 12.0 * kDeg, 2.5 * kDeg);
  EXPECT_GT(r.back().edge_angle, 8.0 * kDeg);
  EXPECT_NEAR(r.back().angle, 12.0 * kDeg, 0.4 * kDeg);
}

namespace
{
/// A 160 x 120 map holding @p level inside a bar through its middle along @p angle (image axes, y down), @p half_along
/// by @p half_across px (an infinite half_along: a band), blurred by 2 px.
cv::Mat barMap(double angle, double half_along, double half_across, double level)
{
  cv::Mat map(120, 160, CV_32F, cv::Scalar(0));
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x)
    {
      const double along = (x - 80) * std::cos(angle) + (y - 60) * std::sin(angle);
      const double across = -(x - 80) * std::sin(angle) + (y - 60) * std::cos(angle);
      map.at<float>(y, x) =
          static_cast<float>(std::abs(along) < half_along && std::abs(across) < half_across ? level : 0.0);
    }
  cv::GaussianBlur(map, map, cv::Size(), 2.0);
  return map;
}
}  // namespace

TEST(EdgeDirection, AStraightEdgeAndNone)
{
  cv::Mat mask(120, 160, CV_8U, cv::Scalar(0));
  // A band along a line at 30 deg (image axes, y down) through the middle.
  const double a = 30.0 * kDeg;
  const cv::Mat map = barMap(a, std::numeric_limits<double>::infinity(), 15, 20.0);
  mask.setTo(255);
  const EdgeDirection e = edgeDirection(map, mask);
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.angle, a, 1.0 * kDeg);
  EXPECT_GT(e.coherence, 0.9);
  EXPECT_FALSE(edgeDirection(cv::Mat(120, 160, CV_32F, cv::Scalar(5)), mask).valid);  // flat: no edge
  EXPECT_FALSE(edgeDirection(map, cv::Mat()).valid);
}

TEST(ImprintRegistration, AJumpFurtherThanTheObjectCanTurnIsRefused)
{
  // A bar's map turned about the middle of the map (the full size equal to it: scale 1).
  const auto bar = [](double angle) { return barMap(angle, 40, 12, 30.0); };
  cv::Mat mask;
  cv::compare(bar(0.0), 15.0, mask, cv::CMP_GT);
  ImprintRegistration reg;
  ASSERT_TRUE(reg.start(mask, bar(0.0), 1.0, 5));
  double angle = 0, sigma = 0, quality = 0;
  ASSERT_TRUE(reg.track(bar(2.0 * kDeg), cv::Mat(), 0.5, 5.0 * kDeg, angle, sigma, quality));
  EXPECT_NEAR(angle, 2.0 * kDeg, 0.3 * kDeg);
  // 10 deg more in one frame, with 5 deg allowed: refused, and the last pose kept ...
  EXPECT_FALSE(reg.track(bar(12.0 * kDeg), cv::Mat(), 0.5, 5.0 * kDeg, angle, sigma, quality));
  // ... so that a frame near it registers again, ...
  ASSERT_TRUE(reg.track(bar(4.0 * kDeg), cv::Mat(), 0.5, 5.0 * kDeg, angle, sigma, quality));
  EXPECT_NEAR(angle, 4.0 * kDeg, 0.3 * kDeg);
  // ... and without the limit the same jump is taken.
  ASSERT_TRUE(reg.track(bar(14.0 * kDeg), cv::Mat(), 0.5, 0.0, angle, sigma, quality));
  EXPECT_NEAR(angle, 14.0 * kDeg, 0.5 * kDeg);
}

TEST(ImprintRegistration, AnImprintThatChangesItsShapeAsItTurnsIsFollowedFromFrameToFrame)
{
  // A bar that narrows from 14 to 3 px across while it turns to 36 deg (a mat deforming as it twists): against the
  // stable contact's template the correlation falls under the quality asked for long before the end.
  const auto bar = [](int k) { return barMap(1.5 * k * kDeg, 40, 14.0 - 0.45 * k, 30.0); };
  cv::Mat mask;
  cv::compare(bar(0), 15.0, mask, cv::CMP_GT);
  ImprintRegistration reg;
  ASSERT_TRUE(reg.start(mask, bar(0), 1.0, 5));
  double angle = 0, sigma = 0, quality = 0;
  for (int k = 1; k <= 24; ++k)
  {
    ASSERT_TRUE(reg.track(bar(k), cv::Mat(), 0.9, 5.0 * kDeg, angle, sigma, quality)) << "frame " << k;
    EXPECT_NEAR(angle, 1.5 * k * kDeg, 1.0 * kDeg) << "frame " << k;
  }
  EXPECT_GT(reg.rekeyed(), 0);
  EXPECT_GT(sigma, 0.0);
}

TEST(ImprintRegistration, AgreesWithOpenCVsEnhancedCorrelationCoefficient)
{
  // The registration's own ECC against cv::findTransformECC (MOTION_EUCLIDEAN, the same smoothing) on a bar turned
  // and shifted, with dots masked out of the frame: the same angle, shift and correlation.
  const cv::Mat start = barMap(0.0, 40, 12, 30.0);
  cv::Mat mask;
  cv::compare(start, 15.0, mask, cv::CMP_GT);
  ImprintRegistration reg;
  ASSERT_TRUE(reg.start(mask, start, 1.0, 5));
  const cv::Mat frame = barMap(3.0 * kDeg, 40, 12, 30.0), shift = (cv::Mat_<float>(2, 3) << 1, 0, 1.5, 0, 1, -0.8);
  cv::Mat moved;
  cv::warpAffine(frame, moved, shift, frame.size());
  cv::RNG rng(3);
  cv::Mat noise(moved.size(), CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.5);
  moved += noise;
  cv::Mat valid(moved.size(), CV_32F, cv::Scalar(1.0));
  for (int k = 0; k < 6; ++k)
  {
    cv::circle(valid, cv::Point(50 + 12 * k, 55 + (k % 2) * 8), 3, cv::Scalar(0.0), cv::FILLED);
  }
  double angle = 0, sigma = 0, quality = 0;
  ASSERT_TRUE(reg.track(moved, valid, 0.5, 0.0, angle, sigma, quality));

  const cv::Rect box = cv::boundingRect(mask);
  const cv::Rect with_margin(box.x - 3, box.y - 3, box.width + 6, box.height + 6);
  cv::Mat warp = (cv::Mat_<float>(2, 3) << 1, 0, with_margin.x, 0, 1, with_margin.y), binary;
  cv::compare(valid, 0.5, binary, cv::CMP_GT);
  const double rho =
      cv::findTransformECC(start(with_margin), moved, warp, cv::MOTION_EUCLIDEAN,
                           cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-4), binary, 3);
  EXPECT_NEAR(angle, std::atan2(warp.at<float>(1, 0), warp.at<float>(0, 0)), 0.03 * kDeg);
  EXPECT_NEAR(angle, 3.0 * kDeg, 0.2 * kDeg);
  EXPECT_NEAR(quality, rho, 2e-3);
}
