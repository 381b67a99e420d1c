#pragma once
/**
 * The contact map and the imprint registration of the rotation detector (ROS-free; OpenCV only).
 *
 * ContactMap: per frame, the change against the reference M0 (a global flicker gain taken out, the markers' dots
 * masked out, smoothed over the valid pixels), the contact mask where it exceeds a threshold (learnt from the noise
 * while nothing touches), and the map at ~160 px wide for the imprint.
 *
 * ImprintRegistration: the map's box at stable contact, registered (rotation and shift, ECC) against each later
 * map, with the Fisher information of the angle, so that the imprint follows the object itself.
 */
#include <opencv2/core.hpp>

namespace rotation_detector
{
/// A texture (see textureMap()) inside and outside a region, and the pixels it is from.
struct RegionTexture
{
  double inside = 0.0, outside = 0.0;  ///< 0 where no pixel is measured
  int inside_pixels = 0, outside_pixels = 0;
};

/// How textured the gel looks, whole and per pixel (textureMap()).
struct TextureMap
{
  /// The RMS of the detail over every measured pixel, a share of the brightness (0 if none).
  double texture = 0.0;
  cv::Mat detail;           ///< CV_32F, squared detail (grey levels^2) at the reduced size; -1: not measured
  double brightness = 0.0;  ///< mean grey level of the reduced image

  /// The texture where @p region (CV_8U, detail's size) is non-zero, and where it is zero.
  RegionTexture split(const cv::Mat& region) const;
};

/**
 * How textured the gel looks in @p gray (CV_8U), the marker dots of @p dots (CV_8U, non-zero on a dot; empty: none)
 * masked out with a ring round them (their halos): the detail between ~0.1 and ~0.2 marker spacings (@p spacing, px),
 * per pixel, and its RMS a share of the mean brightness. A free gel is smooth between its dots (the real GelSight
 * Minis: 0.0085-0.0151); a pressed one shows its imprint's shading (up to 0.071). Brightness and flicker cancel out.
 * It needs no reference: it tells whether the reference itself holds a contact. Computed on the image halved until
 * the spacing is 10-20 px.
 */
TextureMap textureMap(const cv::Mat& gray, const cv::Mat& dots, double spacing);

/// The dominant direction of a contact map's edges (its structure tensor).
struct EdgeDirection
{
  bool valid = false;      ///< false: no gradient in the region
  double angle = 0.0;      ///< rad in (-pi/2, pi/2], image axes (x right, y down): the edges' direction
  double coherence = 0.0;  ///< 0 (no direction: a round or blotchy imprint) .. 1 (straight, parallel edges)
};

/**
 * The direction of the edges of @p map (ContactMap::small()) in and around @p mask (CV_8U, any size, resized to the
 * map's): the orientation of the map's structure tensor, the squared gradients summed over the mask grown by 3 px of
 * the map, where @p valid (ContactMap::smallValid(); empty: everywhere) is >= 0.25 over the gradient's 3 x 3. It
 * follows an imprint's outline and ridges as they turn, also where the imprint is not rigid (an edge sweeping across
 * the gel), where a registration fails.
 */
EdgeDirection edgeDirection(const cv::Mat& map, const cv::Mat& mask, const cv::Mat& valid = cv::Mat());

class ContactMap
{
public:
  /// Forgets the learnt noise (a new reference).
  void resetNoise() { noise_ = 2.0; }

  /**
   * The contact in @p bgr against @p reference (CV_8UC3, same size). @p dots and @p reference_dots mask the
   * markers of this frame and of the reference; @p kernel (odd px) is the smoothing; @p threshold the map level of
   * contact (<= 0: from the noise); regions under half of @p min_area px are dropped. With @p learn_noise (nothing
   * touched so far) an empty mask updates the noise.
   */
  void update(const cv::Mat& bgr, const cv::Mat& reference, const cv::Mat& dots, const cv::Mat& reference_dots,
              int kernel, double threshold, double min_area, bool learn_noise);

  const cv::Mat& mask() const { return mask_; }    ///< CV_8U, 255 in contact
  int area() const { return area_; }               ///< px in contact (of mask(), counted once per frame)
  const cv::Mat& small() const { return small_; }  ///< CV_32F, the map at ~160 px wide
  double scale() const { return scale_; }          ///< small() / full size
  /// CV_32F, small()'s size: the share of unmasked (not dot) pixels each value of small() was smoothed from.
  const cv::Mat& smallValid() const { return small_valid_; }
  double noise() const { return noise_; }
  void clearMask()
  {
    mask_.release();
    area_ = 0;
  }

private:
  static double flickerGain(const cv::Mat& bgr, const cv::Mat& reference);
  void learnNoise(const cv::Mat& smooth);

  double noise_ = 2.0;
  double scale_ = 1.0;
  int area_ = 0;
  cv::Mat work_, diff_, valid_, smooth_, norm_, mask_, small_, small_valid_;
};

class ImprintRegistration
{
public:
  /// The imprint's template: @p map (ContactMap::small()) over the box of @p mask (full size) scaled by @p scale,
  /// a few pixels of margin around it; @p kernel is the map's smoothing (px, full size). False (not tracking) when
  /// the box is too small or holds no information on the angle.
  bool start(const cv::Mat& mask, const cv::Mat& map, double scale, int kernel);
  void stop() { tracking_ = false; }
  bool tracking() const { return tracking_; }

  /**
   * Registers @p map against the template from the last warp, on the pixels where @p valid (ContactMap::smallValid();
   * empty: all) is over 0.5: there the marker dots, which move with the gel and not with the object, are left out.
   * On success returns true with the angle (rad), its standard deviation and the correlation. Success: a correlation
   * of at least @p min_quality, and an angle within @p max_turn rad (<= 0: any), plus three of the last
   * registration's standard deviations, of the last one's. A registration that turns further from one frame to the
   * next than the object can has fallen into another minimum of the correlation (a round or sweeping outline): it is
   * refused and the last warp kept, so that the next frame starts from the imprint's last true pose.
   *
   * Where the frame does not register against the template (the imprint has changed its shape since, or turned
   * past the template's reach: a mat that deforms as it turns), it is registered against the last frame that did
   * with a correlation of kKeyQuality or more (a key frame), under the same two tests; if it registers there, that
   * frame's imprint becomes the template, the angle carries on from that frame's, and its variance is added to the new
   * template's.
   */
  bool track(const cv::Mat& map, const cv::Mat& valid, double min_quality, double max_turn, double& angle,
             double& sigma, double& quality);

  /// Fisher information of the angle of a registration of @p map (rotation and shift), per unit pixel noise
  /// variance, for noise shared over @p kernel x @p kernel pixels.
  static double rotationInformation(const cv::Mat& map, double kernel);

  /// Times the template was taken again from a later frame (track()) since start().
  int rekeyed() const { return rekeyed_; }

private:
  /// Takes the template from @p key (a frame's map) over @p box, with the information for @p kernel_ pixels of
  /// smoothing; false where the box holds none.
  bool setTemplate(const cv::Mat& key, const cv::Rect& box);
  /// The box, in the key frame's map, that the template's warp covers there (clipped to the map).
  cv::Rect keyBox() const;

  /// Correlation from which a registered frame is good enough to become the template (a key frame).
  static constexpr double kKeyQuality = 0.8;

  cv::Mat template_;            // CV_32F, the contact's box of the map at stable contact (or at the last rekey)
  cv::Mat smooth_template_;     // it smoothed as the registration reads it (3x3 Gaussian)
  cv::Mat warp_;                // CV_32F 2x3, template -> current map, the last registration
  cv::Mat key_map_;             // CV_32F, the map of the last frame registered with kKeyQuality (a copy)
  cv::Mat key_warp_;            // its warp
  double key_sigma_ = 0.0;      // rad, its angle's standard deviation, the template's own
  double information_ = 0.0;    // per unit noise variance: 1 / var(angle) of the registration
  double variance_ = 0.0;       // of the template's values
  double sigma_ = 0.0;          // rad, standard deviation of the last registration's angle, the template's own
  double base_angle_ = 0.0;     // rad, the template's angle against the stable contact's (0 until a rekey)
  double base_variance_ = 0.0;  // rad^2, its variance
  double kernel_ = 1.0;         // px of the map, its smoothing
  int rekeyed_ = 0;
  bool tracking_ = false;
};

}  // namespace rotation_detector
