/**
 * @file markers.h
 * @brief GelSight marker dots: detection as dark blobs against a wide blur, with learnt size, spacing and
 *        darkness; tracking that keeps every reference marker's identity through a grasp. No ROS in here.
 */
#pragma once

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

namespace rotation_detector
{
/// One detected dot.
struct Blob
{
  cv::Point2d center;  ///< px, darkness-weighted centroid
  double area = 0.0;   ///< px^2
  double peak = 0.0;   ///< grey levels, darkest point below the local background
};

struct MarkerDetectorConfig
{
  double min_area = 0.0;    ///< px^2; 0 = learnt from the reference (0.3 x median dot area)
  double max_area = 0.0;    ///< px^2; 0 = learnt (3 x median dot area)
  double threshold = 0.0;   ///< grey levels below the background; 0 = learnt (0.4 x median dot peak)
  double min_fill = 0.4;    ///< area / bounding-box area: round dots fill ~0.78
  double max_aspect = 3.0;  ///< bounding-box aspect ratio
};

/**
 * Finds dark dots. Until learn() it uses generic bounds derived from the image size; learn() fixes the dot
 * size, the darkness threshold and the grid spacing from the reference frame's dots.
 */
class MarkerDetector
{
public:
  explicit MarkerDetector(const MarkerDetectorConfig& config = {}) : config_(config) {}

  /// Dots in an 8-bit gray image. @p dot_mask (optional) receives the dark pixels (CV_8U, 255).
  std::vector<Blob> detect(const cv::Mat& gray, cv::Mat* dot_mask = nullptr);

  /// Learns size, darkness and spacing from @p reference; false when there are too few dots (< 4).
  bool learn(const std::vector<Blob>& reference);
  bool learnt() const { return learnt_; }
  void forget() { learnt_ = false; }

  double spacing() const { return spacing_; }
  double dotArea() const { return dot_area_; }

private:
  MarkerDetectorConfig config_;
  bool learnt_ = false;
  double spacing_ = 0.0;
  double dot_area_ = 0.0;
  double threshold_ = 0.0;
  double min_area_ = 0.0;
  double max_area_ = 0.0;
  cv::Mat background_, dark_, mask_, labels_, stats_, centroids_;
};

/// A reference marker followed through the frames.
struct Track
{
  cv::Point2d reference;  ///< px, in the reference frame (M0)
  cv::Point2d position;   ///< px, now (a prediction while lost)
  cv::Point2d velocity;   ///< px / frame
  bool found = true;      ///< matched to a detection in the last frame
  int lost_frames = 0;
};

/**
 * Frame-to-frame assignment with a motion prior (each marker's own velocity, corrected by its matched
 * neighbours' flow), a gate, and one-to-one greedy assignment by distance. A marker without a detection
 * inside its gate is flagged lost, not guessed into the estimate.
 */
class MarkerTracker
{
public:
  void reset(const std::vector<Blob>& reference);
  /// Assigns @p blobs to the tracks; @p gate is the largest distance (px) from the prediction.
  void update(const std::vector<Blob>& blobs, double gate);
  const std::vector<Track>& tracks() const { return tracks_; }
  int found() const;
  bool empty() const { return tracks_.empty(); }

private:
  std::vector<Track> tracks_;
};

/// Median distance from each point to its nearest neighbour (the grid spacing of a marker set), 0 if < 2.
double medianNearestDistance(const std::vector<cv::Point2d>& points);

/// What a set of dots looks like as a marker grid: the figures a reference is validated with.
struct GridStats
{
  int count = 0;
  double spacing = 0.0;   ///< px, median nearest-neighbour distance
  double spread = 0.0;    ///< interquartile range of the nearest-neighbour distances / their median: ~0.05 for
                          ///< a grid (square or hexagonal, also distorted), ~0.5 for dots at random
  double dot_area = 0.0;  ///< px^2, median
  /// Median dot diameter (of a disc of dot_area) / spacing: a dot is smaller than the gap between dots.
  double dotShare() const { return spacing > 0 ? 2.0 * std::sqrt(dot_area / M_PI) / spacing : 0.0; }
};

/// The grid figures of @p blobs (all zero below two).
GridStats gridStats(const std::vector<Blob>& blobs);

}  // namespace rotation_detector
