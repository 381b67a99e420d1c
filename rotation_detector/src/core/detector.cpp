#include "rotation_detector/detector.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace rotation_detector
{
namespace
{
/// Contact markers whose rigid fit's sigma says how well they move together. Two fix a rigid motion all but exactly:
/// their residual, and so their sigma, says nothing of how well they follow the object (on the second tuning set,
/// two rim markers read +2.5 deg while the gel turned -1.7).
constexpr int kMinFitMarkers = 3;

/// Two measurements of one angle, weighted by the inverse of their variances.
struct Fused
{
  double angle;
  double sigma;
};

Fused inverseVarianceMean(double a, double sigma_a, double b, double sigma_b)
{
  const double wa = 1.0 / (sigma_a * sigma_a), wb = 1.0 / (sigma_b * sigma_b);
  return { (wa * a + wb * b) / (wa + wb), 1.0 / std::sqrt(wa + wb) };
}

/// The rigid fit's centre of rotation where its turn defines one (0.5 deg), else the markers' centroid.
cv::Point2d rotationCentre(const RigidFit& fit)
{
  return fit.hasCenter(0.5 * M_PI / 180.0) ? fit.center() : fit.centroid_from;
}
}  // namespace

const char* toString(State state)
{
  switch (state)
  {
    case State::kNoContact:
      return "NO_CONTACT";
    case State::kContact:
      return "CONTACT";
    case State::kStable:
      return "STABLE";
    case State::kRotating:
      return "ROTATING";
    case State::kTranslating:
      return "TRANSLATING";
    case State::kLosingContact:
      return "LOSING_CONTACT";
  }
  return "?";
}

const char* toString(InputError error)
{
  switch (error)
  {
    case InputError::kNone:
      return "ok";
    case InputError::kEmpty:
      return "empty image";
    case InputError::kBadType:
      return "not an 8-bit gray or BGR image";
    case InputError::kBlack:
      return "all black (sensor LEDs off or lens covered?)";
    case InputError::kSaturated:
      return "saturated (exposure too high?)";
    case InputError::kBadEncoding:
      return "unsupported encoding (bgr8, rgb8 or mono8)";
    case InputError::kBadSize:
      return "bad size (zero, or a row step shorter than a row)";
    case InputError::kTruncated:
      return "truncated data (less than step x height bytes)";
  }
  return "?";
}

const char* toString(ReferenceError error)
{
  switch (error)
  {
    case ReferenceError::kNone:
      return "ok";
    case ReferenceError::kTooFewMarkers:
      return "too few marker dots";
    case ReferenceError::kUnsteady:
      return "the frames averaged were not still";
    case ReferenceError::kNotAGrid:
      return "not a marker grid";
    case ReferenceError::kGridMismatch:
      return "not the configured grid (expected_markers)";
    case ReferenceError::kGridChanged:
      return "unlike the grid learnt before";
  }
  return "?";
}

std::string DetectorConfig::validate() const
{
  std::ostringstream e;
  if (!(rotation_threshold > 0 && rotation_threshold < M_PI / 2))
    e << "rotation_threshold must be in (0, pi/2) rad";
  else if (reference_frames < 1 || reference_frames > 100)
    e << "reference_frames must be in [1, 100]";
  else if (!(reference_max_change >= 0 && reference_max_change <= 255))
    e << "reference_max_change must be in [0, 255] grey levels (0 = off)";
  else if (!(reference_max_spread >= 0 && reference_max_spread <= 10))
    e << "reference_max_spread must be in [0, 10] (0 = off)";
  else if (expected_markers < 0 || expected_markers > 100000)
    e << "expected_markers must be in [0, 100000] (0 = any)";
  else if (reference_retries < 1 || reference_retries > 100)
    e << "reference_retries must be in [1, 100]";
  else if (!(free_gel_texture >= 0 && free_gel_texture <= 1))
    e << "free_gel_texture must be in [0, 1] (0 = off)";
  else if (!(free_gel_ratio >= 0 && free_gel_ratio <= 0.95))
    e << "free_gel_ratio must be in [0, 0.95] (0 = off)";
  else if (!(drift_rate >= 0 && drift_rate <= 1))
    e << "drift_rate must be in [0, 1]";
  else if (contact_threshold < 0 || contact_threshold > 255)
    e << "contact_threshold must be in [0, 255] (0 = from the noise)";
  else if (!(contact_min_area > 0 && contact_min_area < 1))
    e << "contact_min_area must be a share of the image in (0, 1)";
  else if (contact_frames < 1 || release_frames < 1 || onset_frames < 1)
    e << "contact_frames, release_frames and onset_frames must be >= 1";
  else if (unstable_frames < 1 || unstable_frames > 10)
    e << "unstable_frames must be in [1, 10]";
  else if (!(unstable_marker_sigma >= 0 && unstable_marker_sigma <= 30 * M_PI / 180))
    e << "unstable_marker_sigma must be in [0, 30] deg (0 = off)";
  else if (soft_stable_frames < 1 || hard_stable_frames < soft_stable_frames)
    e << "stable frames must satisfy 1 <= soft_stable_frames <= hard_stable_frames";
  else if (!(stable_motion > 0))
    e << "stable_motion must be > 0 px/frame";
  else if (!(onset_angle > 0 && onset_angle < rotation_threshold))
    e << "onset_angle must be in (0, rotation_threshold)";
  else if (!(onset_translation > 0 && onset_translation < 2))
    e << "onset_translation must be a share of the spacing in (0, 2)";
  else if (!(paper_onset_fraction > 0 && paper_onset_fraction <= 1))
    e << "paper_onset_fraction must be in (0, 1]";
  else if (min_contact_markers < 2)
    e << "min_contact_markers must be >= 2";
  else if (!(slip_sigmas >= 0 && slip_sigmas <= 10))
    e << "slip_sigmas must be in [0, 10]";
  else if (!(imprint_max_rate >= 0))
    e << "imprint_max_rate must be >= 0 rad/s (0 = off)";
  else if (!(outlier > 0))
    e << "outlier must be > 0";
  else if (!(loss_area_fraction >= 0 && loss_area_fraction <= 0.8))
    e << "loss_area_fraction must be in [0, 0.8] (0 = off)";
  else if (!(loss_area_rate >= 0 && loss_area_rate <= 0.9))
    e << "loss_area_rate must be in [0, 0.9] (0 = off)";
  return e.str();
}

RotationDetector::RotationDetector(const DetectorConfig& config) : config_(config), markers_(config.markers)
{
  const std::string error = config.validate();
  if (!error.empty())
  {
    throw std::invalid_argument(error);
  }
}

void RotationDetector::setConfig(const DetectorConfig& config)
{
  const std::string error = config.validate();
  if (!error.empty())
  {
    throw std::invalid_argument(error);
  }
  config_ = config;
}

void RotationDetector::reset()
{
  forgetReference();
  reference_error_ = ReferenceError::kNone;
  reference_detail_.clear();
  reference_refusals_ = reference_retakes_ = 0;
  reference_note_.clear();
  last_ = Result();
}

void RotationDetector::forgetReference()
{
  reference_count_ = 0;
  reference_sum_.release();
  reference_.release();
  reference_grays_.clear();
  reference_texture_ = TextureMap();
  markers_.forget();
  tracker_ = MarkerTracker();
  contact_run_ = release_run_ = contact_frame_count_ = onset_run_ = free_run_ = 0;
  last_motion_ = -1.0;
  stable_positions_.clear();
  contact_ids_.clear();
  contact_.clearMask();
}

void RotationDetector::fillReference(Result& r) const
{
  r.reference_error = reference_error_;
  r.reference_detail = reference_detail_;
  r.reference_refusals = reference_refusals_;
  r.reference_texture = reference_texture_.texture;
  r.reference_in_contact = config_.free_gel_texture > 0 && reference_texture_.texture > config_.free_gel_texture;
  r.reference_retakes = reference_retakes_;
  r.reference_note = reference_note_;
}

bool RotationDetector::freerThanReference(const TextureMap& now) const
{
  if (contact_.mask().empty() || contact_.area() == 0)
  {
    return false;  // nothing differs from the reference
  }
  cv::Mat region;
  cv::resize(contact_.mask(), region, now.detail.size(), 0, 0, cv::INTER_AREA);
  cv::compare(region, 127, region, cv::CMP_GT);
  const RegionTexture a = now.split(region), b = reference_texture_.split(region);
  if (a.inside_pixels < 20 || a.inside <= 0 || b.inside <= 0)
  {
    return false;
  }
  if (a.outside_pixels < 0.15 * (a.inside_pixels + a.outside_pixels) || a.outside <= 0 || b.outside <= 0)
  {
    // The change covers (nearly) all of the gel: the whole frames, the free gel's level unknown.
    return now.texture < config_.free_gel_ratio * reference_texture_.texture;
  }
  // Where the frame differs from the reference, which of the two looks like the free gel around it (the same in
  // both)? A contact on a free reference: the frame deviates there. A reference that held a contact now gone: the
  // reference deviates, by more than 1 / free_gel_ratio beyond the frame, either way (a textured or a smooth object).
  const double free_level = std::sqrt(a.outside * b.outside);
  const double now_off = std::abs(std::log(a.inside / free_level)), ref_off = std::abs(std::log(b.inside / free_level));
  return ref_off - now_off > -std::log(config_.free_gel_ratio);
}

bool RotationDetector::retakeIfFreed(Result& r, const TextureMap& now)
{
  free_run_ = freerThanReference(now) ? free_run_ + 1 : 0;
  if (free_run_ < config_.reference_frames)
  {
    return false;
  }
  // Where they differ, the frame has looked like the free gel and the reference not, for some frames: what the
  // reference held was a contact (a recording or a reset that started in contact), now gone. Everything measured
  // against it is void; a clean one is taken.
  char text[300];
  std::snprintf(text, sizeof(text),
                "frame %lld: the gel came free where it differed from the reference for %d frames (texture %.4f, the "
                "reference's %.4f): the reference held a contact, retaken",
                static_cast<long long>(r.frame), free_run_, r.gel_texture, reference_texture_.texture);
  reference_note_ = text;
  ++reference_retakes_;
  const double texture = r.gel_texture;
  Result out = endedContact(r);
  out.referenced = false;
  out.markers_tracked = 0;
  out.gel_texture = texture;
  forgetReference();
  fillReference(out);
  r = out;
  return true;
}

Result RotationDetector::process(const cv::Mat& image, double stamp)
{
  Result r = last_;
  r.rereferenced = false;
  r.error = InputError::kNone;
  cv::Mat bgr, gray;
  if (!convertInput(image, r, bgr, gray))
  {
    return r;
  }
  if (size_ != image.size())
  {
    const bool had = size_.area() > 0;
    reset();
    size_ = image.size();
    r = Result();
    r.rereferenced = had;
  }
  if (!markers_.learnt() || reference_.empty())
  {
    return addReferenceFrame(bgr, gray, stamp, r.rereferenced);
  }

  const std::vector<Blob> blobs = markers_.detect(gray, &dots_);
  tracker_.update(blobs, 0.5 * markers_.spacing());
  r.markers_tracked = tracker_.found();
  ++r.frame;
  const double min_area = config_.contact_min_area * size_.area();
  contact_.update(bgr, reference_u8_, dots_, reference_dots_, mapKernel(), config_.contact_threshold, min_area,
                  last_.state == State::kNoContact);
  if (config_.free_gel_ratio > 0)
  {
    const TextureMap texture = textureMap(gray, dots_, markers_.spacing());
    r.gel_texture = texture.texture;
    if (retakeIfFreed(r, texture))
    {
      last_ = r;
      return r;
    }
  }
  r.contact_area = contact_.area();
  const bool touching = r.contact_area >= min_area;
  advanceContact(r, touching, bgr, stamp);
  releaseIfLetGo(r, touching);
  if ((r.state == State::kStable || r.state == State::kRotating || r.state == State::kTranslating ||
       r.state == State::kLosingContact) &&
      !contactCollapsing(r, touching, stamp))
  {
    measure(r, stamp);
  }
  r.referenced = true;
  fillReference(r);
  last_ = r;
  return r;
}

bool RotationDetector::convertInput(const cv::Mat& image, Result& r, cv::Mat& bgr, cv::Mat& gray)
{
  if (image.empty())
  {
    r.error = InputError::kEmpty;
    return false;
  }
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
  {
    r.error = InputError::kBadType;
    return false;
  }
  // `gray` and `bgr` may be views of the caller's buffer (often a ROS message): the caller's locals, gone with
  // process(). The members (gray_, dots_, ...) only ever hold the detector's own buffers, so no later frame writes
  // into, or reads from, memory the caller has freed (issue 12: a mono8 frame kept in gray_, then a bgr8 one
  // converted into it).
  if (image.channels() == 1)
  {
    gray = image;
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  }
  else
  {
    bgr = image;
    cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
    gray = gray_;
  }
  const double mean = cv::mean(gray)[0];
  if (mean < 5.0 || mean > 250.0)
  {
    r.error = mean < 5.0 ? InputError::kBlack : InputError::kSaturated;
    return false;
  }
  return true;
}

Result RotationDetector::addReferenceFrame(const cv::Mat& bgr, const cv::Mat& gray, double stamp, bool rereferenced)
{
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3);
  if (reference_sum_.empty())
  {
    reference_sum_ = cv::Mat::zeros(bgr.size(), CV_32FC3);
  }
  reference_sum_ += f;
  reference_grays_.push_back(gray.clone());  // a copy: gray may be the caller's buffer
  if (++reference_count_ >= config_.reference_frames)
  {
    takeReference(stamp);
  }
  Result r;
  r.referenced = !reference_.empty();
  r.unstable = last_.unstable;  // latched across a retaken reference (reset() clears it)
  fillReference(r);
  last_ = r;
  r.rereferenced = rereferenced;
  return r;
}

void RotationDetector::advanceContact(Result& r, bool touching, const cv::Mat& bgr, double stamp)
{
  if (r.state == State::kNoContact)
  {
    contact_run_ = touching ? contact_run_ + 1 : 0;
    if (contact_run_ >= config_.contact_frames)
    {
      r.state = State::kContact;
      r.contact_stamp = stamp;
      contact_frame_count_ = contact_run_;
      last_motion_ = -1.0;
      release_run_ = 0;
    }
    else if (config_.drift_rate > 0)
    {
      // Nothing touches: let the reference follow slow lighting drift.
      cv::accumulateWeighted(bgr, reference_, config_.drift_rate);  // 8-bit into the float reference, as it is
      reference_.convertTo(reference_u8_, CV_8UC3);
    }
  }
  else if (r.state == State::kContact)
  {
    ++contact_frame_count_;
    const double motion = contactMotion();
    const bool steady =
        last_motion_ >= 0 && motion < config_.stable_motion && std::abs(motion - last_motion_) < config_.stable_motion;
    last_motion_ = motion;
    if ((contact_frame_count_ >= config_.soft_stable_frames && steady) ||
        contact_frame_count_ >= config_.hard_stable_frames)
    {
      r.state = State::kStable;
      r.stable_stamp = stamp;
      enterStable(stamp);
    }
  }
}

double RotationDetector::contactMotion() const
{
  double sum = 0.0;
  int n = 0;
  for (const Track& t : tracker_.tracks())
  {
    const cv::Point ip(cvRound(t.position.x), cvRound(t.position.y));
    if (t.found && ip.inside(cv::Rect(0, 0, size_.width, size_.height)) && contact_.mask().at<uint8_t>(ip))
    {
      sum += cv::norm(t.velocity);
      ++n;
    }
  }
  return n ? sum / n : 0.0;
}

void RotationDetector::releaseIfLetGo(Result& r, bool touching)
{
  if (r.state == State::kNoContact)
  {
    return;
  }
  release_run_ = touching ? 0 : release_run_ + 1;
  if (release_run_ >= config_.release_frames)
  {
    // Let go: back to waiting for contact; `unstable` stays latched until reset().
    r = endedContact(r);
    contact_run_ = onset_run_ = 0;
    stable_positions_.clear();
    contact_ids_.clear();
  }
}

Result RotationDetector::endedContact(const Result& r) const
{
  Result out;
  out.referenced = true;
  out.unstable = r.unstable;
  out.frame = last_.frame + 1;
  out.markers_tracked = tracker_.found();
  return out;
}

void RotationDetector::takeReference(double stamp)
{
  (void)stamp;
  reference_ = reference_sum_ / static_cast<double>(reference_count_);
  reference_.convertTo(reference_u8_, CV_8UC3);
  cv::Mat gray;
  cv::cvtColor(reference_u8_, gray, cv::COLOR_BGR2GRAY);
  const double change = referenceChange(gray);
  reference_grays_.clear();
  std::vector<Blob> blobs = markers_.detect(gray);
  std::string why;
  ReferenceError error = ReferenceError::kNone;
  GridStats grid;
  if (!markers_.learn(blobs))
  {
    error = ReferenceError::kTooFewMarkers;
    why = std::to_string(blobs.size()) + " dots in the reference, at least 4 needed";
  }
  else
  {
    blobs = markers_.detect(gray, &reference_dots_);
    grid = gridStats(blobs);
    error = checkReference(grid, change, why);
  }
  if (error != ReferenceError::kNone)
  {
    // Not a reference to measure against: retake it from the next frames.
    markers_.forget();
    reference_.release();
    reference_sum_.release();
    reference_count_ = 0;
    reference_error_ = error;
    reference_detail_ = why;
    ++reference_refusals_;
    return;
  }
  reference_texture_ = textureMap(gray, reference_dots_, markers_.spacing());
  cv::dilate(reference_dots_, reference_dots_, cv::Mat(), cv::Point(-1, -1), 2);
  tracker_.reset(blobs);
  contact_.resetNoise();
  reference_error_ = ReferenceError::kNone;
  reference_detail_.clear();
  grid_changed_run_ = 0;
  previous_grid_ = grid;
  previous_size_ = size_;
}

double RotationDetector::referenceChange(const cv::Mat& mean_gray) const
{
  double worst = 0.0;
  const double level = cv::mean(mean_gray)[0];
  cv::Mat mean_f, frame_f, diff;
  mean_gray.convertTo(mean_f, CV_32F);
  for (const cv::Mat& frame : reference_grays_)
  {
    // A global gain first: LED flicker changes the whole image alike and is followed anyway.
    const double frame_level = cv::mean(frame)[0];
    frame.convertTo(frame_f, CV_32F, frame_level > 1.0 ? level / frame_level : 1.0);
    cv::absdiff(frame_f, mean_f, diff);
    worst = std::max(worst, cv::mean(diff)[0]);
  }
  return worst;
}

ReferenceError RotationDetector::checkReference(const GridStats& g, double change, std::string& why)
{
  char text[400];
  if (config_.reference_max_change > 0 && change > config_.reference_max_change)
  {
    std::snprintf(text, sizeof(text),
                  "the %d frames averaged differ from their mean by %.1f grey levels (at most %.1f, "
                  "reference_max_change): noise, flicker or a touch",
                  config_.reference_frames, change, config_.reference_max_change);
    why = text;
    return ReferenceError::kUnsteady;
  }
  if (g.count < 4)
  {
    why = std::to_string(g.count) + " dots in the reference, at least 4 needed";
    return ReferenceError::kTooFewMarkers;
  }
  // A marker grid: regular nearest-neighbour distances, dots clearly smaller than the gaps, a few pixels apart.
  const bool irregular = config_.reference_max_spread > 0 && g.spread > config_.reference_max_spread;
  if (irregular || g.spacing < 4.0 || g.dotShare() < 0.1 || g.dotShare() > 0.8)
  {
    std::snprintf(text, sizeof(text),
                  "%d dots %.1f px apart (at least 4), spacing spread %.2f (at most %.2f, reference_max_spread), dots "
                  "%.2f of the spacing wide (0.1 to 0.8)",
                  g.count, g.spacing, g.spread, config_.reference_max_spread, g.dotShare());
    why = text;
    return ReferenceError::kNotAGrid;
  }
  if (config_.expected_markers > 0 &&
      (g.count < 0.5 * config_.expected_markers || g.count > 1.5 * config_.expected_markers))
  {
    std::snprintf(text, sizeof(text), "%d dots; the configured grid has %d (expected_markers, 0.5 to 1.5 x)", g.count,
                  config_.expected_markers);
    why = text;
    return ReferenceError::kGridMismatch;
  }
  if (previous_grid_.count > 0 && previous_size_ == size_)
  {
    const GridStats& p = previous_grid_;
    const double count = static_cast<double>(g.count) / p.count, spacing = g.spacing / p.spacing,
                 area = g.dot_area / std::max(1.0, p.dot_area);
    const bool unlike = count < 0.5 || count > 2.0 || spacing < 0.8 || spacing > 1.25 || area < 1.0 / 3 || area > 3.0;
    if (unlike && ++grid_changed_run_ < config_.reference_retries)
    {
      std::snprintf(text, sizeof(text),
                    "%d dots %.1f px apart, %.0f px^2 each; the grid learnt before: %d, %.1f px, %.0f px^2 (taken as "
                    "the new grid after %d such references in a row, reference_retries)",
                    g.count, g.spacing, g.dot_area, p.count, p.spacing, p.dot_area, config_.reference_retries);
      why = text;
      return ReferenceError::kGridChanged;
    }
  }
  return ReferenceError::kNone;
}

bool RotationDetector::contactCollapsing(Result& r, bool touching, double stamp)
{
  const double area = r.contact_area;
  const double share = peak_area_ > 0 ? area / peak_area_ : 1.0;
  const double before = previous_area_;
  const double step = before > 0 ? area / before : 1.0;
  previous_area_ = area;
  const double rate = config_.loss_area_rate;
  const bool jump = rate > 0 && (step < 1.0 - rate || step > 1.0 / (1.0 - rate));
  const double grown = rate > 0 ? 1.0 / (1.0 - rate) : std::numeric_limits<double>::infinity();
  if (r.state != State::kLosingContact)
  {
    if (!jump && !(share < config_.loss_area_fraction))
    {
      peak_area_ = std::max(peak_area_, area);
      return false;
    }
    // What the markers and the imprint show while the contact leaves is the object leaving, not it turning: the
    // last measurement stands (r is the last frame's) and nothing is taken from this frame.
    resume_state_ = r.state;
    r.state = State::kLosingContact;
    contact_gone_ = !touching;
    // A steady contact larger than this is a new one: far above its peak; after it grew in a jump (more of the object
    // pressed in, not the imprint that was registered), above both its peak and the area before the jump by the rate
    // (no larger than either: a dip undone, rim adhesion letting go; on a real Mini's release the contact grew 65% in
    // two frames, to 1.25 x its peak: resumed, its imprint read -21 deg).
    const double far = peak_area_ > 0 ? grown * peak_area_ : std::numeric_limits<double>::infinity();
    new_contact_area_ = jump && step > 1.0 ? std::min(far, std::max(peak_area_, grown * before)) : far;
    return true;
  }
  contact_gone_ = contact_gone_ || !touching;
  if ((contact_gone_ && touching) || (!jump && area > new_contact_area_))
  {
    // Touching again after the contact was gone, or a steady contact far larger than the one that was measured (the
    // object pressed in anew): a new contact, which settles before it is measured.
    r = endedContact(r);
    r.contact_area = area;
    r.state = State::kContact;
    r.contact_stamp = stamp;
    contact_frame_count_ = 0;
    last_motion_ = -1.0;
    onset_run_ = 0;
    return true;
  }
  const bool like_before = share >= 1.2 * config_.loss_area_fraction && share <= grown;
  if (!contact_gone_ && !jump && like_before)
  {
    // The contact is back as it was (a dip): measuring resumes where it was.
    r.state = resume_state_;
    return false;
  }
  return true;
}

void RotationDetector::enterStable(double stamp)
{
  (void)stamp;
  const auto& tracks = tracker_.tracks();
  stable_positions_.assign(tracks.size(), cv::Point2d());
  contact_ids_.clear();
  contact_weights_.clear();
  cv::Mat dilated, inside;
  cv::dilate(contact_.mask(), dilated, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
  // Depth inside the contact: the stick region is its interior, the rim lags behind.
  cv::distanceTransform(dilated, inside, cv::DIST_L2, 3);
  const double depth_scale = std::max(1.0, config_.stick_depth * markers_.spacing());
  for (size_t i = 0; i < tracks.size(); ++i)
  {
    stable_positions_[i] = tracks[i].position;
    const cv::Point ip(cvRound(tracks[i].position.x), cvRound(tracks[i].position.y));
    if (tracks[i].found && ip.inside(cv::Rect(0, 0, size_.width, size_.height)) && dilated.at<uint8_t>(ip))
    {
      contact_ids_.push_back(static_cast<int>(i));
      const double w = std::min(1.0, std::max(0.3, inside.at<float>(ip) / depth_scale));
      contact_weights_.push_back(w * w * w * w);
    }
  }
  const Orientation region = regionOrientation(contact_.mask());
  stable_centroid_ = region.centroid;
  const EdgeDirection edge = edgeDirection(contact_.small(), contact_.mask(), contact_.smallValid());
  stable_edge_ = edge.angle;
  stable_edge_valid_ = edge.valid;
  edge_turn_ = 0.0;
  measured_stamp_ = 0.0;
  still_sum_ = 0.0;
  still_count_ = 0;
  peak_area_ = previous_area_ = region.area;  // the mask's pixel count, as contact_.area()
  // Markers count as inside when they sit a quarter spacing or more inside the contact: a thin edge (a pen,
  // a wrench) has markers along its rim only, which barely follow it.
  int deep = 0;
  for (size_t k = 0; k < contact_ids_.size(); ++k)
  {
    const cv::Point2d& p = tracks[contact_ids_[k]].position;
    deep += inside.at<float>(cvRound(p.y), cvRound(p.x)) >= 0.25 * markers_.spacing() ? 1 : 0;
  }
  use_markers_ = deep >= config_.min_contact_markers;
  // The imprint's reference: the map over the contact's box (a margin of a few pixels around it).
  imprint_.stop();
  if (!contact_.mask().empty() && peak_area_ > 0)
  {
    imprint_.start(contact_.mask(), contact_.small(), contact_.scale(), mapKernel());
  }
  onset_run_ = 0;
  slip_ = markers_astray_ = false;
}

int RotationDetector::mapKernel() const
{
  return std::max(3, static_cast<int>(markers_.spacing() * 0.3) | 1);
}

void RotationDetector::measure(Result& r, double stamp)
{
  const auto& tracks = tracker_.tracks();
  std::vector<cv::Point2d> from, to, m0;
  std::vector<double> weights;
  // A marker the contact has left (its outline moved on) no longer moves with the object: it is left out, unless
  // fewer than two would remain.
  const cv::Mat& mask = contact_.mask();
  const auto touched = [&](const cv::Point2d& p)
  {
    const int reach = 3;
    for (const cv::Point d :
         { cv::Point(0, 0), cv::Point(reach, 0), cv::Point(-reach, 0), cv::Point(0, reach), cv::Point(0, -reach) })
    {
      const cv::Point q(cvRound(p.x) + d.x, cvRound(p.y) + d.y);
      if (q.inside(cv::Rect(0, 0, mask.cols, mask.rows)) && mask.at<uint8_t>(q))
        return true;
    }
    return false;
  };
  std::vector<size_t> found, inside;
  for (size_t k = 0; k < contact_ids_.size(); ++k)
  {
    const Track& t = tracks[contact_ids_[k]];
    if (t.found)
    {
      found.push_back(k);
      if (mask.empty() || touched(t.position))
        inside.push_back(k);
    }
  }
  for (const size_t k : inside.size() >= 2 ? inside : found)
  {
    const Track& t = tracks[contact_ids_[k]];
    from.push_back(stable_positions_[contact_ids_[k]]);
    to.push_back(t.position);
    weights.push_back(contact_weights_[k]);
    m0.push_back(t.reference);
  }
  r.contact_markers = static_cast<int>(from.size());
  const TranslationFit shift = fitTranslation(from, to);
  r.translation = shift.mean;

  double angle = 0.0;
  bool rotation_seen = false, sure = false;
  r.marker_angle = r.marker_sigma = r.imprint_angle = r.imprint_sigma = r.imprint_quality = 0.0;
  // An imprint that is leaving (the object slides out, the contact shrinks) is LOSING_CONTACT, never measured here.
  // The turn the object can make since the last frame measured (frames dropped or lost in between count).
  const double interval =
      measured_stamp_ > 0 && stamp > measured_stamp_ ? std::min(0.5, stamp - measured_stamp_) : 0.04;
  measured_stamp_ = stamp;
  // The contact markers' rigid fit: the marker method's angle, and in every method whether the gel has started to
  // turn (its angle over the rigid onset angle and three of its standard deviations).
  const RigidFit gel =
      from.size() >= 2 ? fitRigid(from, to, weights, config_.outlier * markers_.spacing()) : RigidFit();
  const double gel_sigma = rigidAngleSigma(from, weights, gel);
  const bool gel_turning = gel.valid && std::abs(gel.angle) >= std::max(config_.onset_angle, 3.0 * gel_sigma);
  // Once the gel turns (or the state is ROTATING), the dots, which turn with the gel, lag the object under slip and
  // pull the registration towards the gel's angle (on a contact of a few markers it then never reaches an onset):
  // their pixels are left out. Before, they sit where the template has them, and leaving them out would only add
  // noise from their masks' edges.
  const cv::Mat& valid = r.state == State::kRotating || gel_turning ? contact_.smallValid() : cv::Mat();
  const bool imprint =
      imprint_.track(contact_.small(), valid, config_.min_imprint_quality, config_.imprint_max_rate * interval,
                     r.imprint_angle, r.imprint_sigma, r.imprint_quality);
  if (use_markers_ && r.contact_markers >= 2)
  {
    r.method = Method::kMarkers;
    measureMarkers(r, from, to, m0, gel, gel_sigma, angle, rotation_seen);
  }
  else if (imprint)
  {
    // Too few markers inside: follow the imprint of the contact region instead.
    r.method = Method::kContour;
    angle = r.imprint_angle;
    r.center_of_rotation = stable_centroid_;
    r.direction_confidence = 1.0;
    const double sigma = fuseFewMarkers(r, gel, gel_sigma, angle);
    // No onset from noise: the turn must stand out of its own uncertainty, three standard deviations in one frame
    // or 2.5 in onset_frames frames in a row, both from the template and from where the imprint sat while the object
    // was still, its first reference_frames frames in STABLE (a small imprint's registration can sit off its
    // template by a steady fraction of a degree, which its sigma, from the noise alone, does not hold).
    const double still = still_count_ > 0 ? still_sum_ / still_count_ : 0.0;
    const double turn = std::min(std::abs(angle), std::abs(angle - still));
    rotation_seen = turn >= std::max(config_.contour_onset_angle, 2.5 * sigma);
    sure = turn >= std::max(config_.contour_onset_angle, 3.0 * sigma);
    if (r.state == State::kStable && !rotation_seen && still_count_ < config_.reference_frames)
    {
      still_sum_ += angle;
      ++still_count_;
    }
  }
  else if (!slip_ && !markers_astray_ && fewMarkersUsable(r, gel, gel_sigma))
  {
    // No imprint (its registration lost or refused), but markers inside that have not seen the object slip under
    // them: their turn, however few (a rotation seen stands, a new one must stand out of their noise).
    r.method = Method::kMarkers;
    angle = r.marker_angle = gel.angle;
    r.marker_sigma = gel_sigma;
    r.center_of_rotation = rotationCentre(gel);
    r.direction_confidence = 1.0;
    rotation_seen =
        r.state == State::kRotating || std::abs(angle) >= std::max(config_.contour_onset_angle, 3.0 * gel_sigma);
  }
  else
  {
    // Nothing measured in this frame: the last angle, and a rotation seen, stand.
    r.method = Method::kNone;
    angle = r.angle;
    rotation_seen = r.state == State::kRotating;
  }
  if (r.method == Method::kMarkers && imprint)
  {
    fuseImprint(r, angle);
  }
  else if (r.method == Method::kMarkers && slip_)
  {
    // The object has slipped under the gel, and its imprint is lost: the markers measure the gel it left behind.
    // The last angle stands, unless the gel has turned further the same way (the object has turned at least as far).
    if (!((angle > 0) == (r.angle > 0) && std::abs(angle) > std::abs(r.angle)))
    {
      angle = r.angle;
      r.method = Method::kNone;
    }
    rotation_seen = rotation_seen || r.state == State::kRotating;
  }
  decide(r, angle, rotation_seen, sure, shift.magnitude >= config_.onset_translation * markers_.spacing(), stamp);
  measureEdge(r);
}

void RotationDetector::measureEdge(Result& r)
{
  // Under this coherence the direction is mostly noise (a blotchy imprint): the turn is held, not followed through it.
  constexpr double kMinCoherence = 0.3;
  const EdgeDirection edge = edgeDirection(contact_.small(), contact_.mask(), contact_.smallValid());
  r.edge_angle = edge_turn_;
  r.edge_coherence = edge.coherence;
  if (!edge.valid || !stable_edge_valid_ || edge.coherence < kMinCoherence)
  {
    return;
  }
  // A direction is only known modulo 180 deg: the turn nearest to the last frame's.
  double turn = edge.angle - stable_edge_;
  turn += M_PI * std::round((edge_turn_ - turn) / M_PI);
  edge_turn_ = turn;
  r.edge_angle = turn;
}

void RotationDetector::measureMarkers(Result& r, const std::vector<cv::Point2d>& from,
                                      const std::vector<cv::Point2d>& to, const std::vector<cv::Point2d>& m0,
                                      const RigidFit& fit, double sigma, double& angle, bool& rotation_seen) const
{
  if (config_.estimator == Estimator::kRigid)
  {
    angle = fit.angle;
    r.marker_angle = angle;
    r.marker_sigma = sigma;
    r.center_of_rotation = rotationCentre(fit);
    const AngleVote vote = voteAngle(from, to, r.center_of_rotation);
    r.direction_confidence =
        vote.valid ? (std::signbit(vote.angle) == std::signbit(angle) ? vote.confidence : 1.0 - vote.confidence) : 0.0;
    rotation_seen = std::abs(angle) >= config_.onset_angle;
    return;
  }
  const CenterFit center = fitCenter(from, to);
  if (center.valid)
  {
    const AngleVote vote = voteAngle(from, to, center.center);
    r.center_of_rotation = center.center;
    r.direction_confidence = vote.confidence;
    // A near-even split is the paper's radial/static false positive: not rotating.
    angle = vote.valid && vote.confidence >= 0.6 ? vote.angle : 0.0;
  }
  rotation_seen = paperOnset(from, to, m0) && angle != 0.0;
}

bool RotationDetector::paperOnset(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to,
                                  const std::vector<cv::Point2d>& m0) const
{
  // d1 = Ms - M0 and d2 = Mc - M0 differ in direction, or |Mc - Ms| is large.
  int over = 0;
  for (size_t i = 0; i < from.size(); ++i)
  {
    const cv::Point2d d1 = from[i] - m0[i], d2 = to[i] - m0[i];
    bool hit = cv::norm(to[i] - from[i]) >= config_.paper_onset_magnitude;
    if (cv::norm(d1) > 1.0 && cv::norm(d2) > 1.0)
    {
      const double c = d1.dot(d2) / (cv::norm(d1) * cv::norm(d2));
      hit = hit || std::acos(std::max(-1.0, std::min(1.0, c))) >= config_.paper_onset_vector_angle;
    }
    over += hit ? 1 : 0;
  }
  return !from.empty() && over >= config_.paper_onset_fraction * from.size();
}

void RotationDetector::fuseImprint(Result& r, double& angle)
{
  slip_ = slip_ || slipping(r.imprint_angle, angle, slipMargin(r.imprint_sigma, r.marker_sigma));
  if (slip_)
  {
    // Rotational slip: the object (its imprint) turns on while the gel's markers stay behind, for the rest of the
    // contact.
    angle = r.imprint_angle;
    r.method = Method::kContour;
  }
  else if (r.marker_sigma > 0 && std::isfinite(r.marker_sigma))
  {
    // Both see the same turn: the markers (whose rim lags) and the imprint (weak on a round, smooth one),
    // weighted by the inverse of their variances (the rigid estimator only). The onset stays the markers'.
    angle = inverseVarianceMean(angle, r.marker_sigma, r.imprint_angle, r.imprint_sigma).angle;
  }
}

double RotationDetector::fuseFewMarkers(Result& r, const RigidFit& gel, double gel_sigma, double& angle)
{
  // Too few markers to carry the measurement, but some inside: their rigid fit still says how far the gel has
  // turned. Where the imprint agrees with it, the object has not slipped under the gel and the two measure the same
  // turn: weighted by the inverse of their variances (alone, the registration of a near-round imprint flips between
  // minima several degrees apart, and a steady bias of a few degrees on a pressed ellipse raised a false onset).
  if (!fewMarkersUsable(r, gel, gel_sigma) || !(r.imprint_sigma > 0))
  {
    return r.imprint_sigma;
  }
  r.marker_angle = gel.angle;
  r.marker_sigma = gel_sigma;
  // The markers turned beyond the imprint, by three standard deviations of the two: the gel there moved unlike the
  // object (a contact sliding out drags its rim markers). Should the imprint be lost before both are measured again,
  // they are not taken alone (seed 10 grasp_0179, a strip sliding out: -2.6 deg against the imprint's +0.3 at 0.02,
  // then -3.0 deg alone and ROTATING). Not for the rest of the contact: on the real Minis, markers that disagreed in
  // one frame of a wiggle agree with the edge's direction in the next ones (cheese_tube/exp_num_3/camera_0, frames
  // 102-105).
  const double apart = gel.angle - r.imprint_angle;
  markers_astray_ = (apart > 0) == (gel.angle > 0) && std::abs(apart) >= 3.0 * std::hypot(r.imprint_sigma, gel_sigma);
  // Rotational slip (slipping()): once slipping, the object turns on under the gel for the rest of the contact: the
  // imprint alone. Nor are the two fused where they disagree by as much otherwise: rim markers of a contact this
  // small can move unlike the object (an outline moving over them).
  const double margin = slipMargin(r.imprint_sigma, gel_sigma);
  slip_ = slip_ || slipping(r.imprint_angle, gel.angle, margin);
  if (slip_ || std::abs(r.imprint_angle - gel.angle) > margin)
  {
    return r.imprint_sigma;
  }
  const Fused fused = inverseVarianceMean(gel.angle, gel_sigma, r.imprint_angle, r.imprint_sigma);
  angle = fused.angle;
  return fused.sigma;
}

double RotationDetector::slipMargin(double imprint_sigma, double gel_sigma) const
{
  const double both = std::isfinite(gel_sigma) ? std::hypot(imprint_sigma, gel_sigma) : imprint_sigma;
  return config_.slip_margin + config_.slip_sigmas * both;
}

bool RotationDetector::slipping(double imprint_angle, double gel_angle, double margin) const
{
  // Rotational slip starts where the gel's twist holds no more torque: only from a gel that has turned
  // (slip_check_angle), and the object then turns on in its direction, beyond the markers by @p margin
  // (slipMargin()). An imprint that turns away from still markers is an outline moving over them, or the
  // registration's noise.
  return std::abs(gel_angle) >= config_.slip_check_angle && (imprint_angle > 0) == (gel_angle > 0) &&
         std::abs(imprint_angle) - std::abs(gel_angle) > margin;
}

bool RotationDetector::fewMarkersUsable(const Result& r, const RigidFit& gel, double gel_sigma)
{
  return r.contact_markers >= kMinFitMarkers && gel.valid && gel_sigma > 0 && std::isfinite(gel_sigma);
}

void RotationDetector::decide(Result& r, double angle, bool rotation_seen, bool sure, bool shifted, double stamp)
{
  if (r.state == State::kStable)
  {
    onset_run_ = (rotation_seen || shifted) ? onset_run_ + 1 : 0;
    // A contour turn past 3 sigma is well above its noise: it needs no debounce.
    if (onset_run_ >= (r.method == Method::kContour && rotation_seen && sure ? 1 : config_.onset_frames))
    {
      r.onset_stamp = stamp;
      r.state = rotation_seen ? State::kRotating : State::kTranslating;
    }
  }
  else
  {
    r.state = rotation_seen || (!shifted && r.state == State::kRotating) ? State::kRotating : State::kTranslating;
  }
  // Before the onset the markers' measurement is reported as it is (the state says it is no rotation yet); the
  // contour method's is too noisy below its onset threshold.
  r.angle = r.state == State::kStable && r.method != Method::kMarkers ? 0.0 : angle;
  if (r.state == State::kRotating && std::abs(r.angle) >= config_.rotation_threshold)
  {
    // unstable_frames in a row, one way: the jolt of a contact being let go reads one frame, or flips sign. The run
    // goes on from the last frame only where that one was part of it (any other state, LOSING_CONTACT too, ends it).
    // A frame whose contact markers do not move as one body (a contact deforming before it is lost), or with nothing
    // measured (the last angle held), is part of the run but does not count.
    const bool goes_on = unstable_run_ > 0 && last_.state == State::kRotating && (r.angle > 0) == (last_.angle > 0);
    const bool deforming = config_.unstable_marker_sigma > 0 && r.contact_markers >= kMinFitMarkers &&
                           r.marker_sigma >= config_.unstable_marker_sigma && std::isfinite(r.marker_sigma);
    const bool measured = r.method != Method::kNone;
    unstable_run_ = (goes_on ? unstable_run_ : 0) + (deforming || !measured ? 0 : 1);
    r.unstable = r.unstable || unstable_run_ >= config_.unstable_frames;
  }
  else
  {
    unstable_run_ = 0;
  }
}

}  // namespace rotation_detector
