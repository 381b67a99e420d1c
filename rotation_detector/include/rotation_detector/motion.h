/**
 * @file motion.h
 * @brief Motion of the contact markers between the stable-contact frame (Ms) and the current one (Mc):
 *        robust rigid fit, the paper's centre of rotation and per-marker angle vote, translation by SVD, and
 *        the orientation of a contact region. No ROS in here.
 */
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace rotation_detector
{
/// A robust 2D rigid motion p' = R(angle) p + t.
struct RigidFit
{
  bool valid = false;
  double angle = 0.0;         ///< rad, about +z of the image (x right, y down): clockwise on screen
  cv::Point2d translation;    ///< px, of the weighted centroid
  cv::Point2d centroid_from;  ///< weighted centroid of the `from` points
  double residual = 0.0;      ///< px, weighted RMS after the fit
  int inliers = 0;            ///< points with full weight at the end
  /// The point the motion keeps fixed, when the rotation is large enough to define it.
  bool hasCenter(double min_angle = 1e-3) const { return valid && std::abs(angle) > min_angle; }
  cv::Point2d center() const;
};

/**
 * Least-squares rotation + translation from @p from to @p to (same size), with prior weights @p weights
 * (empty = all 1) and iteratively re-weighted Huber-type outlier rejection at @p outlier_px.
 * Invalid with fewer than 2 points of non-zero weight.
 */
RigidFit fitRigid(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to,
                  const std::vector<double>& weights = {}, double outlier_px = 1.5, int iterations = 4);

/**
 * Standard deviation (rad) of @p fit's angle: its residual (at least @p min_residual px, the markers' centroid
 * noise) propagated through the weighted least squares, var = s^2 sum w^2 |a|^2 / (sum w |a|^2)^2 with a the
 * points about their weighted centroid. Infinite when the fit is invalid.
 */
double rigidAngleSigma(const std::vector<cv::Point2d>& from, const std::vector<double>& weights, const RigidFit& fit,
                       double min_residual = 0.1);

/// The paper's centre of rotation, in the homogeneous form that also works for vertical motion.
struct CenterFit
{
  bool valid = false;  ///< false when the displacements are all parallel (translation) or too few
  cv::Point2d center;
  double condition = 0.0;  ///< ratio of the normal matrix's eigenvalues (small = ill-conditioned)
};

/**
 * Solves d_i . (C - m_i) = 0 (d_i = to_i - from_i, m_i the midpoint) by weighted least squares with
 * outlier rejection; displacements shorter than @p min_motion px are ignored.
 */
CenterFit fitCenter(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to, double min_motion = 0.3,
                    double min_condition = 0.05);

/// The paper's per-marker angles about a centre and their majority vote.
struct AngleVote
{
  bool valid = false;
  double angle = 0.0;       ///< signed median of the majority group
  double confidence = 0.0;  ///< majority fraction, 0.5..1
  int votes = 0;
};

AngleVote voteAngle(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to, const cv::Point2d& center,
                    double min_radius = 3.0);

/// Displacement statistics: mean shift and how one-directional the displacements are.
struct TranslationFit
{
  cv::Point2d mean;             ///< px
  double magnitude = 0.0;       ///< px, |mean|
  double directionality = 0.0;  ///< 1 - s2 / s1 of the displacement matrix: 1 = all parallel
};

TranslationFit fitTranslation(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to);

/// Orientation of a region from its second moments.
struct Orientation
{
  bool valid = false;
  double angle = 0.0;       ///< rad in (-pi/2, pi/2], of the major axis
  double elongation = 1.0;  ///< sqrt(lambda1 / lambda2)
  double area = 0.0;
  cv::Point2d centroid;
};

Orientation regionOrientation(const cv::Mat& mask);

/// Wraps an angle difference of axes (period pi) into (-pi/2, pi/2].
double wrapHalfTurn(double angle);

}  // namespace rotation_detector
