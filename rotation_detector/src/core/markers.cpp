#include "rotation_detector/markers.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <opencv2/imgproc.hpp>

namespace rotation_detector
{
namespace
{
double median(std::vector<double> v)
{
  if (v.empty())
  {
    return 0.0;
  }
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// The grey level of the darkest response's robust 99.5th percentile (0 to 255).
int darkestLevel(const cv::Mat& dark)
{
  int hist[256] = { 0 };
  for (int y = 0; y < dark.rows; ++y)
  {
    const uint8_t* row = dark.ptr<uint8_t>(y);
    for (int x = 0; x < dark.cols; ++x)
    {
      ++hist[row[x]];
    }
  }
  const int target = static_cast<int>(0.005 * dark.cols * dark.rows);
  int count = 0, level = 255;
  for (; level > 0; --level)
  {
    count += hist[level];
    if (count >= target)
    {
      break;
    }
  }
  return level;
}

/// The centre of component @p label inside @p box, weighted by its darkness, and its peak; false when it has none.
bool weightedCentre(const cv::Mat& labels, const cv::Mat& dark, int label, const cv::Rect& box, Blob& blob)
{
  double sw = 0, sx = 0, sy = 0, peak = 0;
  for (int y = box.y; y < box.y + box.height; ++y)
  {
    const int* lab = labels.ptr<int>(y);
    const uint8_t* d = dark.ptr<uint8_t>(y);
    for (int x = box.x; x < box.x + box.width; ++x)
    {
      if (lab[x] == label)
      {
        const double v = d[x];
        sw += v;
        sx += v * x;
        sy += v * y;
        peak = std::max(peak, v);
      }
    }
  }
  if (sw <= 0)
  {
    return false;
  }
  blob.center = cv::Point2d(sx / sw, sy / sw);
  blob.peak = peak;
  return true;
}
}  // namespace

double medianNearestDistance(const std::vector<cv::Point2d>& points)
{
  if (points.size() < 2)
  {
    return 0.0;
  }
  std::vector<double> nearest;
  nearest.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
  {
    double best = std::numeric_limits<double>::max();
    for (size_t j = 0; j < points.size(); ++j)
    {
      if (i != j)
      {
        best = std::min(best, cv::norm(points[i] - points[j]));
      }
    }
    nearest.push_back(best);
  }
  return median(nearest);
}

GridStats gridStats(const std::vector<Blob>& blobs)
{
  GridStats g;
  g.count = static_cast<int>(blobs.size());
  if (blobs.size() < 2)
  {
    return g;
  }
  std::vector<double> nearest, areas;
  nearest.reserve(blobs.size());
  areas.reserve(blobs.size());
  for (size_t i = 0; i < blobs.size(); ++i)
  {
    double best = std::numeric_limits<double>::max();
    for (size_t j = 0; j < blobs.size(); ++j)
    {
      if (i != j)
      {
        const cv::Point2d d = blobs[i].center - blobs[j].center;
        best = std::min(best, d.dot(d));
      }
    }
    nearest.push_back(std::sqrt(best));
    areas.push_back(blobs[i].area);
  }
  std::sort(nearest.begin(), nearest.end());
  const size_t n = nearest.size();
  g.spacing = nearest[n / 2];
  g.spread = g.spacing > 0 ? (nearest[(3 * n) / 4] - nearest[n / 4]) / g.spacing : 0.0;
  g.dot_area = median(areas);
  return g;
}

std::vector<Blob> MarkerDetector::detect(const cv::Mat& gray, cv::Mat* dot_mask)
{
  CV_Assert(gray.type() == CV_8UC1);
  const int w = gray.cols, h = gray.rows;
  // The background is a box blur about two spacings wide: dots vanish in it, the lighting does not.
  const double spacing = learnt_ ? spacing_ : std::min(w, h) / 7.0;
  int k = static_cast<int>(2 * spacing) | 1;
  k = std::max(7, std::min(k, (std::min(w, h) / 2) | 1));
  cv::blur(gray, background_, cv::Size(k, k), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  cv::subtract(background_, gray, dark_);  // saturates at 0: only darker than the background

  // Before learning: a share of the darkest response.
  const double threshold =
      config_.threshold > 0 ? config_.threshold : (learnt_ ? threshold_ : std::max(8.0, 0.4 * darkestLevel(dark_)));
  cv::threshold(dark_, mask_, threshold, 255, cv::THRESH_BINARY);
  if (dot_mask)
  {
    mask_.copyTo(*dot_mask);
  }
  // Grana's block-based labelling (BBDT), named rather than left to OpenCV's default: pinned to one core, the dot
  // detection of a 640x480 frame took 2.56 ms with the default (Debian's OpenCV 4.6) and 1.37 ms with it. The
  // components, and so the dots found, are the same (BBDT may number them in another order; the per-grasp results
  // of the held-out harder set are equal).
  const int n = cv::connectedComponentsWithStats(mask_, labels_, stats_, centroids_, 8, CV_32S, cv::CCL_GRANA);

  const double min_area = config_.min_area > 0 ? config_.min_area : (learnt_ ? min_area_ : 4.0);
  const double max_area =
      config_.max_area > 0 ? config_.max_area : (learnt_ ? max_area_ : 0.25 * spacing * spacing * 3.2);
  std::vector<Blob> blobs;
  blobs.reserve(n);
  for (int i = 1; i < n; ++i)
  {
    const int* s = stats_.ptr<int>(i);
    const int bx = s[cv::CC_STAT_LEFT], by = s[cv::CC_STAT_TOP], bw = s[cv::CC_STAT_WIDTH], bh = s[cv::CC_STAT_HEIGHT],
              area = s[cv::CC_STAT_AREA];
    if (area < min_area || area > max_area)
    {
      continue;
    }
    // Dots cut by the image border have biased centres: leave them out.
    if (bx == 0 || by == 0 || bx + bw == w || by + bh == h)
    {
      continue;
    }
    const double aspect = static_cast<double>(std::max(bw, bh)) / std::max(1, std::min(bw, bh));
    if (aspect > config_.max_aspect || area < config_.min_fill * bw * bh)
    {
      continue;
    }
    Blob blob;
    if (!weightedCentre(labels_, dark_, i, cv::Rect(bx, by, bw, bh), blob))
    {
      continue;
    }
    blob.area = static_cast<double>(area);
    blobs.push_back(blob);
  }
  return blobs;
}

bool MarkerDetector::learn(const std::vector<Blob>& reference)
{
  if (reference.size() < 4)
  {
    return false;
  }
  std::vector<double> areas, peaks;
  std::vector<cv::Point2d> points;
  for (const auto& b : reference)
  {
    areas.push_back(b.area);
    peaks.push_back(b.peak);
    points.push_back(b.center);
  }
  dot_area_ = median(areas);
  spacing_ = medianNearestDistance(points);
  threshold_ = std::max(6.0, 0.4 * median(peaks));
  min_area_ = 0.3 * dot_area_;
  // Dots grow when they stretch under shear and when they merge less with the background.
  max_area_ = 3.0 * dot_area_;
  learnt_ = spacing_ > 0;
  return learnt_;
}

void MarkerTracker::reset(const std::vector<Blob>& reference)
{
  tracks_.clear();
  tracks_.reserve(reference.size());
  for (const auto& b : reference)
  {
    Track t;
    t.reference = t.position = b.center;
    tracks_.push_back(t);
  }
}

int MarkerTracker::found() const
{
  return static_cast<int>(std::count_if(tracks_.begin(), tracks_.end(), [](const Track& t) { return t.found; }));
}

namespace
{
/// Greedy nearest-first assignment of the tracks @p which (predicted at @p pred) to the free blobs within @p gate px.
void assignNearest(const std::vector<Blob>& blobs, const std::vector<size_t>& which,
                   const std::vector<cv::Point2d>& pred, double gate, std::vector<int>& match, std::vector<char>& taken)
{
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  const double gate2 = gate * gate;
  for (size_t i : which)
  {
    for (size_t j = 0; j < blobs.size(); ++j)
    {
      if (taken[j])
      {
        continue;
      }
      const cv::Point2d d = blobs[j].center - pred[i];
      const double d2 = d.dot(d);
      if (d2 <= gate2)
      {
        pairs.emplace_back(d2, i, j);
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  for (const auto& p : pairs)
  {
    const size_t i = std::get<1>(p), j = std::get<2>(p);
    if (match[i] < 0 && !taken[j])
    {
      match[i] = static_cast<int>(j);
      taken[j] = 1;
    }
  }
}

/// The predictions of the @p unmatched tracks corrected by the median flow residual of their (up to) four nearest
/// matched tracks: a sudden shift that the velocity prior did not foresee.
std::vector<cv::Point2d> correctedPredictions(const std::vector<Blob>& blobs, const std::vector<cv::Point2d>& predicted,
                                              const std::vector<int>& match, const std::vector<size_t>& unmatched)
{
  const size_t nt = predicted.size();
  std::vector<cv::Point2d> residual(nt);
  for (size_t i = 0; i < nt; ++i)
  {
    if (match[i] >= 0)
    {
      residual[i] = blobs[match[i]].center - predicted[i];
    }
  }
  std::vector<cv::Point2d> corrected = predicted;
  for (size_t i : unmatched)
  {
    std::vector<std::pair<double, size_t>> near;
    for (size_t j = 0; j < nt; ++j)
    {
      if (match[j] >= 0)
      {
        near.emplace_back(cv::norm(predicted[j] - predicted[i]), j);
      }
    }
    const size_t k = std::min<size_t>(4, near.size());
    std::partial_sort(near.begin(), near.begin() + k, near.end());
    std::vector<double> rx, ry;
    for (size_t q = 0; q < k; ++q)
    {
      rx.push_back(residual[near[q].second].x);
      ry.push_back(residual[near[q].second].y);
    }
    corrected[i] = predicted[i] + cv::Point2d(median(rx), median(ry));
  }
  return corrected;
}

/// A track after this frame: at its blob @p p (@p matched), else at its prediction, its velocity fading once lost.
void advance(Track& t, bool matched, const cv::Point2d& p)
{
  if (matched)
  {
    // Found in the last frame: the displacement is the velocity. Found again after lost_frames frames of prediction
    // (position is then the predicted one): the prediction's miss is spread over the frames it was away.
    t.velocity = t.found ? p - t.position : t.velocity + (p - t.position) / static_cast<double>(t.lost_frames + 1);
    t.position = p;
    t.found = true;
    t.lost_frames = 0;
    return;
  }
  t.position = p;
  t.found = false;
  ++t.lost_frames;
  if (t.lost_frames > 3)
  {
    t.velocity *= 0.5;
  }
}
}  // namespace

void MarkerTracker::update(const std::vector<Blob>& blobs, double gate)
{
  const size_t nt = tracks_.size();
  std::vector<cv::Point2d> predicted(nt);
  std::vector<size_t> all(nt);
  for (size_t i = 0; i < nt; ++i)
  {
    predicted[i] = tracks_[i].position + tracks_[i].velocity;
    all[i] = i;
  }
  std::vector<int> match(nt, -1);
  std::vector<char> taken(blobs.size(), 0);
  assignNearest(blobs, all, predicted, gate, match, taken);
  // Second pass: the unmatched ones, their predictions corrected by the flow of their matched neighbours.
  std::vector<size_t> unmatched;
  for (size_t i = 0; i < nt; ++i)
  {
    if (match[i] < 0)
    {
      unmatched.push_back(i);
    }
  }
  if (!unmatched.empty() && unmatched.size() < nt)
  {
    const std::vector<cv::Point2d> corrected = correctedPredictions(blobs, predicted, match, unmatched);
    assignNearest(blobs, unmatched, corrected, gate, match, taken);
    for (size_t i : unmatched)
    {
      predicted[i] = corrected[i];
    }
  }
  for (size_t i = 0; i < nt; ++i)
  {
    advance(tracks_[i], match[i] >= 0, match[i] >= 0 ? blobs[match[i]].center : predicted[i]);
  }
}

}  // namespace rotation_detector
