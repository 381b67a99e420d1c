/**
 * @file detector.h
 * @brief The rotation detector: reference, markers, contact, stable contact, rotation onset, angle, centre
 *        of rotation, translation and the contour fallback, frame by frame (METHOD.md sections 1-6).
 *        No ROS in here: images in, a plain Result out.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "rotation_detector/contact.h"
#include "rotation_detector/markers.h"
#include "rotation_detector/motion.h"

namespace rotation_detector
{
/// Same values as tactile_regrasp_msgs/RotationState.
enum class State : uint8_t
{
  kNoContact = 0,
  kContact = 1,
  kStable = 2,
  kRotating = 3,
  kTranslating = 4,
  /// The contact is being lost (release, lift-off, the object sliding out): its area fell under loss_area_fraction
  /// of its largest since stable contact, or changed by more than loss_area_rate in a frame. The measurement is held
  /// at its last value and `unstable` is not raised from it; back to measuring when the area is back (1.2 x
  /// loss_area_fraction to 1 / (1 - loss_area_rate) of the peak, no jump), to kContact (a new contact) when it came
  /// back after the contact was gone, or is steady above 1 / (1 - loss_area_rate) of the peak, or (after the area
  /// grew in a jump) steady above both the peak and 1 / (1 - loss_area_rate) of the area before the jump.
  kLosingContact = 5,
};

/// What produced the angle; same values as RotationState.METHOD_*.
enum class Method : uint8_t
{
  kNone = 0,
  kMarkers = 1,
  kContour = 2,
};

/// How the angle is measured from the contact markers.
enum class Estimator
{
  kRigid,  ///< robust 2D rigid fit (default)
  kPaper,  ///< homogeneous least-squares centre of rotation + per-marker angle majority vote
};

const char* toString(State state);

/// Every threshold of the pipeline. Angles in rad, distances in px, times in frames.
struct DetectorConfig
{
  Estimator estimator = Estimator::kRigid;
  double rotation_threshold = 5.0 * M_PI / 180.0;  ///< |angle| that makes a ROTATING grasp unstable
  /// Measured ROTATING frames in a row past rotation_threshold, in one direction, that raise `unstable`: one frame
  /// can be the jolt of a contact being let go (the real Minis' releases read +-5..21 deg for a frame or two before
  /// the area falls); [1, 10]. Measured: not kLosingContact, and not Method::kNone (a frame whose measurement is
  /// lost holds the last angle: it is part of the run but does not count, as it would confirm a reading with
  /// itself; on the real Minis such frames held +5.7, -5.1 and -21.5 deg while the markers or the imprint's edge
  /// already read the other way).
  int unstable_frames = 2;
  /// Contact markers (3 or more) whose rigid fit leaves their angle this uncertain or more (its standard deviation,
  /// rad) do not move as one body: the contact is deforming, as the real Minis' are before they are lost (of their
  /// frames past rotation_threshold with a sigma over 2 deg, 45 of 46 are within 16 frames of LOSING_CONTACT or the
  /// contact's end; real turns read at most 1.7 where unstable is raised, and of 600 simulated grasps one raises it a
  /// frame later for it). Such a frame neither counts towards unstable_frames nor ends the run; [0, 30 deg], 0 = off.
  double unstable_marker_sigma = 2.0 * M_PI / 180.0;
  int reference_frames = 3;  ///< frames averaged into the reference M0
  // A reference is refused (and retaken from the next frames) when it is not a plausible marker grid:
  /// Grey levels: largest mean |frame - M0| of an averaged frame (sensor noise ~1, real recordings that start in
  /// contact up to ~7.4, random pixels ~33); 0 = off.
  double reference_max_change = 12.0;
  /// Interquartile range / median of the dots' nearest-neighbour distances (simulated grids <= 0.04, real
  /// recordings <= 0.14, random pixels ~0.31); 0 = off.
  double reference_max_spread = 0.22;
  int expected_markers =
      0;  ///< the gel's grid (e.g. 63 for 7x9); a reference outside 0.5..1.5 x it is refused; 0 = any
  int reference_retries = 3;  ///< references in a row unlike the grid learnt before (same size) before it is taken
  // A reference taken while something touches (a recording or a reset that starts in contact) is taken, but:
  /// textureMap() of the reference above this: reported as holding a contact (Result::reference_in_contact); the
  /// real GelSight Minis read 0.0085-0.0151 free, up to 0.071 pressed; [0, 1], 0 = never reported.
  double free_gel_texture = 0.016;
  /// The gel coming free of a contact the reference held: where the frame differs from the reference, the
  /// reference's texture is further from the free gel's around it than the frame's, by more than 1 / this (either
  /// way: a textured or a smooth object), for reference_frames frames in a row (a change over nearly all the gel:
  /// the frame less textured than this share of the reference). The reference is then retaken from the next
  /// frames; [0, 0.95], 0 = never.
  double free_gel_ratio = 0.75;
  double drift_rate = 0.05;  ///< weight of each contact-free frame in M0 (lighting drift)

  double contact_threshold = 0.0;   ///< grey levels of |I - M0| for contact; 0 = from the noise (>= 6)
  double contact_min_area = 0.004;  ///< share of the image a contact must cover
  int contact_frames = 2;           ///< consecutive frames with contact before CONTACT
  int release_frames = 3;           ///< consecutive frames without contact before NO_CONTACT

  int soft_stable_frames = 10;  ///< earliest stable contact (the paper's soft stable contact)
  int hard_stable_frames = 30;  ///< stable contact at the latest (hard stable contact)
  double stable_motion = 0.2;   ///< px/frame: contact markers this still (and this steady) are stable

  /// Rigid: |angle| that starts ROTATING. The contact markers' fit over it (and 3 sigma) is also the gel turning,
  /// from which the imprint registration leaves the dots' pixels out.
  double onset_angle = 0.35 * M_PI / 180.0;
  double onset_translation = 0.12;  ///< share of the grid spacing the contact must shift for TRANSLATING
  int onset_frames = 2;             ///< consecutive frames over an onset threshold (debounce)
  double paper_onset_vector_angle = 8.0 * M_PI / 180.0;  ///< paper: angle between d1 = Ms - M0 and d2 = Mc - M0
  double paper_onset_magnitude = 0.8;                    ///< paper: px of |Mc - Ms|
  double paper_onset_fraction = 0.5;                     ///< paper: share of contact markers over a threshold

  int min_contact_markers = 5;  ///< fewer: the contour method carries the measurement
  /// Contour method: |angle| that starts ROTATING (and 3 sigma in a frame, or 2.5 sigma in onset_frames in a row).
  double contour_onset_angle = 1.0 * M_PI / 180.0;
  double slip_margin = 2.0 * M_PI / 180.0;       ///< contour turning this much beyond the markers: rotational slip
  double slip_check_angle = 2.0 * M_PI / 180.0;  ///< markers' |angle| from which the imprint is checked for slip
  /// Standard deviations (the imprint's and the markers' combined) the imprint must turn beyond the markers, on top
  /// of slip_margin, for rotational slip (both methods); short of it the two are fused (inverse variances; with the
  /// contour method only where they agree within as much), past it the imprint alone carries the rest of the contact.
  double slip_sigmas = 2.0;
  double min_imprint_quality = 0.5;  ///< correlation with its template (stable or key frame) to use it
  /// rad/s the object can turn at most: an imprint registration turning further from one frame to the next has
  /// slipped into another minimum of its correlation and is refused (0 = off). Pi: half a turn per second.
  double imprint_max_rate = M_PI;
  double stick_depth = 1.0;  ///< spacings inside the contact's rim from which a marker counts fully (rim lags)
  double outlier = 0.12;     ///< share of the spacing beyond which a marker is down-weighted
  // A contact being lost (release, lift-off, the object sliding out) is not measured: kLosingContact.
  /// Contact area under this share of its largest since stable contact, [0, 0.8]; 0 = off.
  double loss_area_fraction = 0.5;
  /// Contact area changing by more than this share in one frame (down to 1 - it, or up to 1 / (1 - it): the imprint
  /// is no longer the object's), [0, 0.9]; 0 = off.
  double loss_area_rate = 0.2;
  MarkerDetectorConfig markers;

  /// Empty when usable, else a sentence naming the bad field and its range.
  std::string validate() const;
};

/// Why a frame was not processed.
enum class InputError
{
  kNone,
  kEmpty,
  kBadType,    ///< not 8-bit gray or BGR
  kBlack,      ///< mean below 5: lights off or lens covered
  kSaturated,  ///< mean above 250
  // Found by wrapImage() (input.h), before process():
  kBadEncoding,  ///< not bgr8, rgb8 or mono8
  kBadSize,      ///< zero width or height, or a row step shorter than a row
  kTruncated,    ///< less data than step x height
};

const char* toString(InputError error);

/// Why a reference was refused (Result::reference_error); the detector retakes it from the next frames.
enum class ReferenceError
{
  kNone,
  kTooFewMarkers,  ///< fewer than 4 dots: unlit, out of focus, covered
  kUnsteady,       ///< the averaged frames differ by more than reference_max_change (noise, flicker, a touch)
  kNotAGrid,       ///< the dots are not a grid: irregular spacing, dots as large as the gaps, or under 4 px apart
  kGridMismatch,   ///< not expected_markers (within 0.5..1.5 x)
  kGridChanged,    ///< unlike the grid learnt before at this size (count, spacing, dot size); taken once it repeats
};

const char* toString(ReferenceError error);

/// The verdict on one frame.
struct Result
{
  InputError error = InputError::kNone;  ///< not kNone: the frame was dropped, the rest is the last state
  bool rereferenced = false;             ///< the image size changed: a new reference is being taken
  State state = State::kNoContact;
  bool unstable = false;
  double angle = 0.0;  ///< rad, since stable contact
  double direction_confidence = 0.0;
  cv::Point2d center_of_rotation;  ///< px
  cv::Point2d translation;         ///< px, mean contact-marker shift since stable contact
  Method method = Method::kNone;
  // The two measurements behind the angle, for tuning and debugging (rad; a sigma of 0 = not measured).
  double marker_angle = 0.0;
  double marker_sigma = 0.0;  ///< standard deviation of marker_angle from the rigid fit's residual
  double imprint_angle = 0.0;
  double imprint_sigma = 0.0;    ///< standard deviation of imprint_angle from the registration
  double imprint_quality = 0.0;  ///< correlation with its template (stable or key frame), 0..1
  /// The contact map's edge direction (edgeDirection()): its turn since stable contact (rad, followed through
  /// +-90 deg frame by frame; held while the coherence is under 0.3) and this frame's coherence (0..1; 0 = not
  /// measured). Not used for the angle yet.
  double edge_angle = 0.0;
  double edge_coherence = 0.0;
  int markers_tracked = 0;
  int contact_markers = 0;
  double contact_area = 0.0;   ///< px^2
  double contact_stamp = 0.0;  ///< 0 = none
  double stable_stamp = 0.0;
  double onset_stamp = 0.0;
  int64_t frame = 0;        ///< frames processed since the reference
  bool referenced = false;  ///< the reference M0 is taken (and valid): until then state is kNoContact, 0 markers
  /// Not kNone while the last reference taken since reset() was refused (referenced is false); the next frames make
  /// a new one. reference_detail says why, with the figures; reference_refusals counts them since reset().
  ReferenceError reference_error = ReferenceError::kNone;
  std::string reference_detail;
  int reference_refusals = 0;
  /// textureMap()'s texture of this frame and of the reference (0 until measured).
  double gel_texture = 0.0;
  double reference_texture = 0.0;
  /// The reference looks pressed (reference_texture over free_gel_texture): a recording or a reset that started in
  /// contact. Contacts are still measured against it; it is retaken when the gel comes free.
  bool reference_in_contact = false;
  /// References retaken since reset() because the gel came free of a contact the reference held; reference_note
  /// says when and with which figures (empty if none).
  int reference_retakes = 0;
  std::string reference_note;
};

/// The pipeline's state across frames. Not thread-safe (one caller at a time). It never keeps a view of a
/// caller's image past process() (see there): its member images are always its own memory.
class RotationDetector
{
public:
  /// @throws std::invalid_argument when @p config.validate() is not empty.
  explicit RotationDetector(const DetectorConfig& config = {});

  /**
   * Processes one frame (8-bit BGR or gray) taken at @p stamp seconds.
   *
   * Lifetime: @p image may be a view of a buffer the caller owns (a ROS message borrowed by
   * cv_bridge::toCvShare); it is only read during this call. The detector keeps no view of it, pointer to it
   * or header on it once process() returns, and never writes to it: the caller may free or reuse the buffer
   * right away. Every member image holds memory the detector allocated itself (copied or converted).
   */
  Result process(const cv::Mat& image, double stamp);

  /// Forgets the contact and the reference; the next frames (without contact) make a new one.
  void reset();

  /// Thresholds can change between frames (dynamic reconfigure); the state is kept.
  void setConfig(const DetectorConfig& config);
  const DetectorConfig& config() const { return config_; }

  // For debug drawing.
  const std::vector<Track>& tracks() const { return tracker_.tracks(); }
  const cv::Mat& contactMask() const { return contact_.mask(); }
  const std::vector<int>& contactIds() const { return contact_ids_; }
  const std::vector<cv::Point2d>& stablePositions() const { return stable_positions_; }
  double spacing() const { return markers_.spacing(); }
  const Result& last() const { return last_; }

private:
  void takeReference(double stamp);
  /// Forgets the reference, the markers and the contact (not the refusals, retakes or the `unstable` latch).
  void forgetReference();
  /// The reference's fields of @p r (error, refusals, texture, retakes) from the detector's.
  void fillReference(Result& r) const;
  /// kNone when @p grid (and the averaged frames' @p change) is a plausible reference, else why in @p why.
  ReferenceError checkReference(const GridStats& grid, double change, std::string& why);
  /// True (and the reference forgotten, to be retaken from the next frames) when, for reference_frames frames in a
  /// row, the frame has looked more like a free gel than the reference where they differ: the reference held a
  /// contact that has left.
  bool retakeIfFreed(Result& r, const TextureMap& now);
  /// Where this frame's contact map differs from the reference, the reference's texture is further from the free
  /// gel's around it (the same in both) than the frame's, by more than 1 / free_gel_ratio.
  bool freerThanReference(const TextureMap& now) const;
  /// Largest mean |gain x frame - mean| over the frames averaged into the reference (grey levels).
  double referenceChange(const cv::Mat& mean_gray) const;
  /// @p image as 8-bit BGR and gray (views of it where it already is); false with r.error for a frame it refuses.
  bool convertInput(const cv::Mat& image, Result& r, cv::Mat& bgr, cv::Mat& gray);
  /// Adds a frame to the reference being taken; the state to report meanwhile.
  Result addReferenceFrame(const cv::Mat& bgr, const cv::Mat& gray, double stamp, bool rereferenced);
  /// NO_CONTACT -> CONTACT -> STABLE, and back to NO_CONTACT on release.
  void advanceContact(Result& r, bool touching, const cv::Mat& bgr, double stamp);
  void releaseIfLetGo(Result& r, bool touching);
  /// The result of a frame whose contact has ended: nothing measured, the `unstable` latch of @p r kept.
  Result endedContact(const Result& r) const;
  /// Measuring <-> kLosingContact on the contact area (against its largest since stable contact, and the last
  /// frame's); true while the contact is being lost or begins anew (nothing is measured then).
  bool contactCollapsing(Result& r, bool touching, double stamp);
  /// Mean frame-to-frame motion (px) of the markers inside the contact.
  double contactMotion() const;
  void enterStable(double stamp);
  void measure(Result& r, double stamp);
  /// The turn of the contact map's edge direction since stable contact (Result::edge_angle, edge_coherence).
  void measureEdge(Result& r);
  /// The contact markers' angle from their rigid fit @p fit (angle standard deviation @p sigma), or the paper's vote,
  /// and whether it counts as a rotation.
  void measureMarkers(Result& r, const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to,
                      const std::vector<cv::Point2d>& m0, const RigidFit& fit, double sigma, double& angle,
                      bool& rotation_seen) const;
  /// The paper's onset: enough contact markers moved far enough or turned their direction.
  bool paperOnset(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to,
                  const std::vector<cv::Point2d>& m0) const;
  /// Contour method: the imprint's angle fused with the few contact markers' fit (where they agree and the object
  /// has not slipped); returns the standard deviation of @p angle.
  double fuseFewMarkers(Result& r, const RigidFit& gel, double gel_sigma, double& angle);
  /// Enough contact markers (3), with a valid fit, to measure the gel's turn on a contact too small for the marker
  /// method.
  static bool fewMarkersUsable(const Result& r, const RigidFit& gel, double gel_sigma);
  /// How far the imprint must turn beyond the markers for rotational slip (slip_margin, slip_sigmas; the imprint's
  /// sigma alone where the markers' is not finite).
  double slipMargin(double imprint_sigma, double gel_sigma) const;
  /// Whether the imprint turns on beyond the markers' gel by @p margin (slipMargin()), in its direction, from a gel
  /// that has turned.
  bool slipping(double imprint_angle, double gel_angle, double margin) const;
  /// Rotational slip (the imprint turns on beyond the markers; kept for the rest of the contact, slip_) or, both
  /// seeing the same turn, their fusion.
  void fuseImprint(Result& r, double& angle);
  /// STABLE -> ROTATING / TRANSLATING at the onset, the reported angle and the latched `unstable`.
  /// @p sure: a contour turn past 3 sigma, whose onset needs no second frame.
  void decide(Result& r, double angle, bool rotation_seen, bool sure, bool shifted, double stamp);

  DetectorConfig config_;
  MarkerDetector markers_;
  MarkerTracker tracker_;
  cv::Size size_;
  int reference_count_ = 0;
  cv::Mat reference_sum_;                 // CV_32FC3
  cv::Mat reference_;                     // CV_32FC3, M0
  cv::Mat reference_u8_;                  // CV_8UC3
  cv::Mat reference_dots_;                // CV_8U, dilated dot mask of M0
  std::vector<cv::Mat> reference_grays_;  // copies of the frames being averaged (gray), for their stability
  ReferenceError reference_error_ = ReferenceError::kNone;
  std::string reference_detail_;
  int reference_refusals_ = 0;
  TextureMap reference_texture_;
  int free_run_ = 0;  // frames in a row that looked freer than the reference (freerThanReference())
  int reference_retakes_ = 0;
  std::string reference_note_;
  int grid_changed_run_ = 0;  // references in a row unlike previous_grid_
  GridStats previous_grid_;   // of the last accepted reference, kept across reset()
  cv::Size previous_size_;

  cv::Mat gray_, dots_;
  ContactMap contact_;
  int contact_run_ = 0;
  int release_run_ = 0;
  int contact_frame_count_ = 0;
  double last_motion_ = -1.0;
  int onset_run_ = 0;
  int unstable_run_ = 0;  // measured ROTATING frames in a row past rotation_threshold, one way (decide())

  std::vector<cv::Point2d> stable_positions_;
  std::vector<int> contact_ids_;
  std::vector<double> contact_weights_;
  // The imprint seen in the contact map, registered against the stable contact's map, so that it follows the
  // object itself, also where the gel slips or few markers lie inside.
  ImprintRegistration imprint_;
  bool use_markers_ = true;  // decided at stable contact: enough markers inside, or the contour method
  /// Box size (px, odd) the contact map is smoothed over.
  int mapKernel() const;
  double peak_area_ = 0.0;               // largest contact area since stable contact
  double previous_area_ = 0.0;           // the last measured frame's
  bool contact_gone_ = false;            // the contact vanished while it was being lost
  State resume_state_ = State::kStable;  // the measuring state a kLosingContact returns to
  double new_contact_area_ = 0.0;        // a steady kLosingContact larger than this is a new contact
  cv::Point2d stable_centroid_;
  double stable_edge_ = 0.0;  // the edge direction at stable contact (rad)
  bool stable_edge_valid_ = false;
  bool slip_ = false;            // the object was seen to slip under the gel in this contact
  bool markers_astray_ = false;  // in the last frame of both, a few contact markers turned beyond the imprint
  double edge_turn_ = 0.0;       // the last frame's turn of it, to follow it past +-90 deg
  double measured_stamp_ = 0.0;  // of the last frame measured (0: none since stable contact)
  // The contour method's readings in STABLE short of an onset (their sum and count since stable contact): where
  // the imprint sits while the object is still.
  double still_sum_ = 0.0;
  int still_count_ = 0;

  Result last_;
};

}  // namespace rotation_detector
