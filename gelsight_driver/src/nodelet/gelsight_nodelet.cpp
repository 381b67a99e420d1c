/**
 * GelSight camera driver nodelet: reads frames from a V4L2 camera, an MJPEG stream, a video file or an
 * image folder, crops and resizes them, and publishes `image_raw` + `camera_info` (image_transport).
 *
 * Threading: one capture thread owns the source and publishes; the nodelet's (single-threaded) callback
 * queue runs only the diagnostics timer. State both touch is behind status_mutex_.
 */
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <boost/make_shared.hpp>
#include <camera_info_manager/camera_info_manager.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>

#include "gelsight_driver/exit_status.h"
#include "gelsight_driver/frame_processing.h"
#include "gelsight_driver/frame_source.h"

namespace gelsight_driver
{
class GelSightNodelet : public nodelet::Nodelet
{
public:
  ~GelSightNodelet() override
  {
    running_ = false;
    wake_.notify_all();
    if (thread_.joinable())
    {
      thread_.join();
    }
  }

private:
  using Clock = std::chrono::steady_clock;

  void onInit() override
  {
    if (!readParameters())
    {
      return;
    }
    ros::NodeHandle& nh = getNodeHandle();
    info_manager_ = std::make_unique<camera_info_manager::CameraInfoManager>(nh, camera_name_, camera_info_url_);

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, getPrivateNodeHandle(), getName());
    updater_->setHardwareID(spec_.location);
    updater_->add("GelSight source", this, &GelSightNodelet::diagnose);
    setExpectedRate(fps_ > 0 ? fps_ : 25.0);
    topic_diagnostic_ = std::make_unique<diagnostic_updater::TopicDiagnostic>(
        nh.resolveName("image_raw"), *updater_,
        diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.0, 10),
        diagnostic_updater::TimeStampStatusParam(-1.0, 1.0));
    // The updater publishes once its ~diagnostic_period (1 s) has passed since the last time; polled at the same
    // period, a tick a hair early skipped a whole period (0.5 Hz). Poll it ten times as often.
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.1), [this](const ros::WallTimerEvent&) { updater_->update(); });

    image_transport::ImageTransport it(nh);
    image_publisher_ = it.advertise("image_raw", 5);
    info_publisher_ = nh.advertise<sensor_msgs::CameraInfo>("camera_info", 5);

    running_ = true;
    thread_ = std::thread(&GelSightNodelet::captureLoop, this);
  }

  /// Reads and checks every parameter; a bad one is fatal, with a message that names it.
  /// Empty when the numeric parameters are in range, else the sentence that names the first that is not.
  std::string checkParameters() const
  {
    if (!(fps_ >= 0.0 && fps_ <= 1000.0))
      return "Parameter ~fps is " + std::to_string(fps_) + "; it must be in [0, 1000] (0 = the source's own rate)";
    if (!capture_.fourcc.empty() && capture_.fourcc.size() != 4)
      return "Parameter ~fourcc is '" + capture_.fourcc + "'; it must be 4 characters such as MJPG, or empty";
    if (capture_.width < 0 || capture_.height < 0)
      return "Parameters ~capture_width/~capture_height must be >= 0 (0 = the device's default)";
    if (!(capture_.open_timeout > 0.0 && capture_.read_timeout > 0.0))
      return "Parameters ~open_timeout and ~read_timeout must be > 0 s";
    if (!(retry_min_ > 0.0 && retry_min_ <= retry_max_))
      return "Parameters ~retry_min and ~retry_max must satisfy 0 < retry_min <= retry_max (seconds)";
    if (!(rate_tolerance_ > 0.0 && rate_tolerance_ < 1.0))
      return "Parameter ~rate_tolerance must be in (0, 1)";
    if (!(black_level_ >= 0.0 && black_level_ <= 255.0))
      return "Parameter ~black_level must be in [0, 255] (0 = keep all-black frames)";
    if (frame_id_.empty())
      return "Parameter ~frame_id must not be empty";
    return "";
  }

  bool readParameters()
  {
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string source;
    pnh.param<std::string>("source", source, "/dev/video0");
    try
    {
      spec_ = parseSource(source);
    }
    catch (const std::invalid_argument& e)
    {
      return fatal(std::string("Parameter ~source: ") + e.what());
    }

    PreprocessConfig preprocess;
    pnh.param("crop", preprocess.crop, preprocess.crop);
    pnh.param("width", preprocess.width, preprocess.width);
    pnh.param("height", preprocess.height, preprocess.height);
    try
    {
      preprocessor_ = std::make_unique<FramePreprocessor>(preprocess);
    }
    catch (const std::invalid_argument& e)
    {
      return fatal(std::string("Parameters ~crop/~width/~height: ") + e.what());
    }

    pnh.param("fps", fps_, 0.0);
    pnh.param("loop", loop_, false);
    pnh.param<std::string>("frame_id", frame_id_, "gelsight_optical_frame");
    pnh.param<std::string>("camera_name", camera_name_, "gelsight");
    pnh.param<std::string>("camera_info_url", camera_info_url_, "");
    pnh.param<std::string>("fourcc", capture_.fourcc, capture_.fourcc);
    pnh.param("capture_width", capture_.width, capture_.width);
    pnh.param("capture_height", capture_.height, capture_.height);
    pnh.param("open_timeout", capture_.open_timeout, capture_.open_timeout);
    pnh.param("read_timeout", capture_.read_timeout, capture_.read_timeout);
    pnh.param("retry_min", retry_min_, 0.5);
    pnh.param("retry_max", retry_max_, 5.0);
    pnh.param("rate_tolerance", rate_tolerance_, 0.2);
    pnh.param("wait_for_subscriber", wait_for_subscriber_, false);
    pnh.param("black_level", black_level_, 5.0);

    const std::string bad = checkParameters();
    if (!bad.empty())
    {
      return fatal(bad);
    }
    capture_.fps = fps_ > 0 ? fps_ : 25.0;
    source_ = makeSource(spec_, capture_);
    return true;
  }

  /// Logs @p message as fatal, stops the driver; a standalone node then exits non-zero. Returns false.
  bool fatal(const std::string& message)
  {
    NODELET_FATAL("%s", message.c_str());
    setState("failed", message);
    reportFatal(1);
    if (isStandalone())
    {
      ros::requestShutdown();
    }
    return false;
  }

  void setState(const std::string& state, const std::string& error = "")
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    state_ = state;
    if (!error.empty())
    {
      last_error_ = error;
    }
  }

  void setExpectedRate(double rate)
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    expected_rate_ = rate;
    min_rate_ = rate * (1.0 - rate_tolerance_);
    max_rate_ = rate * (1.0 + rate_tolerance_);
  }

  /// Sleeps until @p deadline or shutdown; false on shutdown.
  bool sleepUntil(Clock::time_point deadline)
  {
    std::unique_lock<std::mutex> lock(wake_mutex_);
    wake_.wait_until(lock, deadline, [this] { return !running_; });
    return running_;
  }

  bool sleepFor(double seconds)
  {
    return sleepUntil(Clock::now() +
                      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds)));
  }

  std::string describe() const { return std::string("GelSight ") + toString(spec_.kind) + " '" + spec_.location + "'"; }

  /// What the capture loop carries from one step to the next.
  struct Capture
  {
    Capture(double retry_min, double retry_max) : backoff(retry_min, retry_max) {}
    Backoff backoff;
    int failed_opens = 0;
    bool lost = false;         ///< the live source failed since it last streamed
    uint64_t pass_frames = 0;  ///< frames published since the source was (re)opened or rewound
    Clock::duration period{};
    Clock::time_point due = Clock::now();
  };

  /// What a step of the capture loop leaves to do: read a frame, go round again, or end the thread.
  enum class Step
  {
    kRead,
    kAgain,
    kStop,
  };

  /// The capture thread: open (retrying with backoff), read, publish; a replay ends, or loops, at its end.
  void captureLoop()
  {
    Capture c(retry_min_, retry_max_);
    while (running_)
    {
      Step step = source_->isOpen() ? Step::kRead : openSource(c);
      if (step == Step::kRead)
        step = readFrame(c);
      if (step == Step::kStop)
        return;
    }
  }

  /// Opens the source. A replay that never opened is fatal; anything else is retried after the backoff.
  Step openSource(Capture& c)
  {
    std::string error;
    if (!source_->open(error))
    {
      if (!spec_.isLive() && !played_)
      {
        fatal("Cannot open " + describe() + ": " + error + ". Check the ~source parameter.");
        return Step::kStop;
      }
      ++c.failed_opens;
      c.lost = true;
      const double wait = c.backoff.next();
      setState("retrying", error);
      // A looped replay that played before: its file or folder went away; it may come back (a copy, a sync).
      NODELET_ERROR_THROTTLE(10.0, "Cannot open %s: %s. Retrying in %.1f s (attempt %d). %s", describe().c_str(),
                             error.c_str(), wait, c.failed_opens,
                             spec_.kind == SourceKind::kDevice
                                 ? "Is it plugged in? List cameras with `v4l2-ctl --list-devices` and set ~source."
                             : spec_.isLive()
                                 ? "Is the stream server running? Check the URL in ~source."
                                 : "It has vanished during the looped replay: put it back or set ~source.");
      return sleepFor(wait) ? Step::kAgain : Step::kStop;
    }
    if (c.lost)
    {
      NODELET_INFO("%s is back after %d failed attempts to reopen it", describe().c_str(), c.failed_opens);
    }
    c.lost = false;
    c.failed_opens = 0;
    c.backoff.reset();
    c.pass_frames = 0;
    size_guard_.reset();
    const double rate = fps_ > 0 ? fps_ : (source_->nativeFps() > 0 ? source_->nativeFps() : 25.0);
    setExpectedRate(rate);
    c.period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
    if (!spec_.isLive() && wait_for_subscriber_ && !waitForSubscriber())
    {
      return Step::kStop;
    }
    c.due = Clock::now();
    setState("streaming");
    NODELET_INFO("Opened %s; publishing %s at %.1f fps%s", describe().c_str(),
                 getNodeHandle().resolveName("image_raw").c_str(), rate,
                 spec_.isLive() ? " (expected)" : (loop_ ? " (replay, looping)" : " (replay)"));
    return Step::kRead;
  }

  /// Reads one frame and hands it on by what the source said.
  Step readFrame(Capture& c)
  {
    cv::Mat raw;
    std::string error;
    Clock::time_point grabbed;
    switch (source_->read(raw, error, grabbed))
    {
      case ReadStatus::kFrame:
        return publishAndPace(raw, grabbed, c);
      case ReadStatus::kBadFrame:
        reject(diagnostic_msgs::DiagnosticStatus::WARN, error, true);
        NODELET_WARN_THROTTLE(5.0, "Dropped a frame of %s: %s. It is not published; replace the file or check the %s.",
                              describe().c_str(), error.c_str(),
                              spec_.isLive() ? "camera's cable and bandwidth" : "source");
        return Step::kAgain;
      case ReadStatus::kEnd:
        return endOfPass(false, error, c);
      case ReadStatus::kEndedEarly:
        return endOfPass(true, error, c);
      case ReadStatus::kFailed:
        break;
    }
    source_->close();
    c.lost = true;
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      ++reconnects_;
    }
    setState("retrying", error);
    NODELET_ERROR_THROTTLE(10.0, "%s stopped delivering frames (%s); reconnecting. Check the cable or the stream.",
                           describe().c_str(), error.c_str());
    return sleepFor(c.backoff.next()) ? Step::kAgain : Step::kStop;
  }

  /// Publishes a frame stamped at capture (live) or now (replay), and paces a replay at its rate.
  Step publishAndPace(const cv::Mat& raw, Clock::time_point grabbed, Capture& c)
  {
    ros::Time stamp = ros::Time::now();
    if (spec_.isLive())
    {
      // Stamp at capture: take off the time spent decoding since the frame left the device.
      stamp -= ros::Duration(std::chrono::duration<double>(Clock::now() - grabbed).count());
    }
    if (publishFrame(raw, stamp))
    {
      ++c.pass_frames;
    }
    if (spec_.isLive())
    {
      return Step::kAgain;
    }
    c.due += c.period;
    // After a stall (a slow disk, a paused process) carry on at the rate instead of bursting to catch up.
    if (c.due < Clock::now() - c.period)
    {
      c.due = Clock::now();
    }
    return sleepUntil(c.due) ? Step::kAgain : Step::kStop;
  }

  /// The end of a replayed pass (``early``: the file ended before the frames it announced): loop, or finish.
  Step endOfPass(bool early, const std::string& error, Capture& c)
  {
    if (early)
    {
      reject(diagnostic_msgs::DiagnosticStatus::ERROR, error, false);
      NODELET_ERROR_THROTTLE(5.0, "%s ended early: %s. Only its whole frames were published; re-record or re-copy it.",
                             describe().c_str(), error.c_str());
    }
    if (c.pass_frames == 0 && !played_)
    {
      fatal("No decodable frame in " + describe() + (early ? " (" + error + ")" : std::string()) +
            ". Is it a video (or image folder) OpenCV can read?");
      return Step::kStop;
    }
    played_ = true;
    if (loop_)
    {
      return rewind(c);
    }
    if (early)
    {
      setState("ended early", error);
    }
    else
    {
      setState("finished");
      NODELET_INFO("Finished replaying %s (%lu frames); set ~loop to repeat it", describe().c_str(),
                   static_cast<unsigned long>(c.pass_frames));
    }
    source_->close();
    while (sleepFor(1.0))
    {
    }
    return Step::kStop;
  }

  /// Starts the next pass of a looped replay; a source gone (or nothing whole in the last pass) is retried with
  /// backoff, as a camera is.
  Step rewind(Capture& c)
  {
    std::string why;
    const bool rewound = source_->rewind(why);
    if (rewound && c.pass_frames > 0)
    {
      c.pass_frames = 0;
      return Step::kAgain;
    }
    if (!rewound)
    {
      reject(diagnostic_msgs::DiagnosticStatus::ERROR, why, false);
      NODELET_ERROR_THROTTLE(10.0, "Cannot rewind %s for the next loop: %s. Retrying; put it back or set ~source.",
                             describe().c_str(), why.c_str());
      setState("retrying", why);
      source_->close();
      c.lost = true;
      ++c.failed_opens;
    }
    c.pass_frames = 0;
    return sleepFor(c.backoff.next()) ? Step::kAgain : Step::kStop;
  }

  /// For replays that must be seen whole: holds the first frame until image_raw has a subscriber.
  bool waitForSubscriber()
  {
    setState("waiting");
    NODELET_INFO("Replay of %s waits for a subscriber on %s (~wait_for_subscriber)", describe().c_str(),
                 image_publisher_.getTopic().c_str());
    while (image_publisher_.getNumSubscribers() == 0)
    {
      if (!sleepFor(0.02))
      {
        return false;
      }
    }
    // camera_info subscribers that registered with the image one connect within milliseconds of it.
    for (int i = 0; i < 25 && info_publisher_.getNumSubscribers() == 0; ++i)
    {
      if (!sleepFor(0.02))
      {
        return false;
      }
    }
    return true;
  }

  /// Records a dropped frame (@p frame) or a source problem for /diagnostics: @p level for kProblemHold seconds.
  void reject(uint8_t level, const std::string& cause, bool frame)
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    rejected_ += frame ? 1 : 0;
    last_problem_ = cause;
    problem_level_ = level;
    problem_time_ = Clock::now();
  }

  /// Converts and publishes one raw frame; a frame that cannot be converted is dropped, never published.
  bool publishFrame(const cv::Mat& raw, const ros::Time& stamp)
  {
    std::string wrong_size;
    if (!size_guard_.accept(raw.size(), wrong_size))
    {
      reject(diagnostic_msgs::DiagnosticStatus::WARN, "wrong size: " + wrong_size, true);
      NODELET_WARN_THROTTLE(5.0,
                            "Dropped %s from %s; all frames of a source must have one size (remove the stray "
                            "image, or reopen the camera)",
                            wrong_size.c_str(), describe().c_str());
      return false;
    }
    const cv::Size size = preprocessor_->outputSize(raw.size());
    auto image = boost::make_shared<sensor_msgs::Image>();
    image->header.stamp = stamp;
    image->header.frame_id = frame_id_;
    image->width = size.width;
    image->height = size.height;
    image->encoding = sensor_msgs::image_encodings::BGR8;
    image->is_bigendian = 0;
    image->step = size.width * 3;
    image->data.resize(static_cast<size_t>(image->step) * image->height);
    // The output is written straight into the message's buffer: no copy between processing and publishing.
    cv::Mat view(size, CV_8UC3, image->data.data(), image->step);
    const FrameError error = preprocessor_->process(raw, view);
    if (error != FrameError::kNone || view.data != image->data.data())
    {
      reject(diagnostic_msgs::DiagnosticStatus::WARN, std::string("cannot convert: ") + toString(error), true);
      NODELET_WARN_THROTTLE(5.0, "Dropped a %dx%d frame with %d channels from %s: %s", raw.cols, raw.rows,
                            raw.channels(), describe().c_str(), toString(error));
      return false;
    }
    if (isBlack(view, black_level_))
    {
      reject(diagnostic_msgs::DiagnosticStatus::WARN, "all black (mean below ~black_level)", true);
      NODELET_WARN_THROTTLE(5.0,
                            "Dropped an all-black frame from %s (mean below ~black_level %.1f): are the "
                            "sensor's LEDs powered and the lens uncovered?",
                            describe().c_str(), black_level_);
      return false;
    }

    auto info = boost::make_shared<sensor_msgs::CameraInfo>(info_manager_->getCameraInfo());
    if (info->width != image->width || info->height != image->height)
    {
      if (info_manager_->isCalibrated())
      {
        NODELET_WARN_THROTTLE(30.0, "Calibration %s is for %ux%u but the images are %ux%u; publishing it unchanged",
                              camera_info_url_.c_str(), info->width, info->height, image->width, image->height);
      }
      else
      {
        info->width = image->width;
        info->height = image->height;
      }
    }
    info->header = image->header;

    if (published_ == 0)
    {
      NODELET_INFO("First frame from %s: %dx%d, %d channels -> %ux%u bgr8 (crop %.0f%%)", describe().c_str(), raw.cols,
                   raw.rows, raw.channels(), image->width, image->height, preprocessor_->config().crop * 100.0);
    }
    image_publisher_.publish(image);
    info_publisher_.publish(info);
    topic_diagnostic_->tick(stamp);
    std::lock_guard<std::mutex> lock(status_mutex_);
    ++published_;
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (state_ == "streaming")
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "streaming from %s", spec_.location.c_str());
    }
    else if (state_ == "finished")
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "finished replaying %s", spec_.location.c_str());
    }
    else if (state_ == "starting" || state_ == "waiting")
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%s %s",
                    state_ == "starting" ? "opening" : "waiting for a subscriber to replay", spec_.location.c_str());
    }
    else
    {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::ERROR, "%s %s: %s", state_.c_str(), spec_.location.c_str(),
                    last_error_.c_str());
    }
    // Dropped frames and a source that ended early or vanished stay visible for kProblemHold s after the last one.
    const double since = std::chrono::duration<double>(Clock::now() - problem_time_).count();
    if (!last_problem_.empty() && since < kProblemHold)
    {
      const std::string message = stat.message + "; " + std::to_string(rejected_) + " frames rejected, last problem " +
                                  std::to_string(static_cast<int>(since)) + " s ago: " + last_problem_;
      stat.summary(std::max<uint8_t>(stat.level, problem_level_), message);
    }
    stat.add("source", spec_.location);
    stat.add("source kind", toString(spec_.kind));
    stat.add("state", state_);
    stat.add("expected rate (fps)", expected_rate_);
    stat.add("frames published", published_);
    stat.add("frames rejected", rejected_);
    stat.add("reconnects", reconnects_);
    stat.add("last error", last_error_);
    stat.add("last problem", last_problem_);
  }

  // Configuration, fixed in onInit().
  SourceSpec spec_;
  CaptureConfig capture_;
  std::unique_ptr<FramePreprocessor> preprocessor_;
  double fps_ = 0.0;
  bool loop_ = false;
  std::string frame_id_;
  std::string camera_name_;
  std::string camera_info_url_;
  double retry_min_ = 0.5;
  double retry_max_ = 5.0;
  double rate_tolerance_ = 0.2;
  bool wait_for_subscriber_ = false;
  double black_level_ = 5.0;
  /// s: how long a dropped frame or a source problem keeps /diagnostics at WARN or ERROR.
  static constexpr double kProblemHold = 10.0;

  // Owned by the capture thread after onInit().
  std::unique_ptr<FrameSource> source_;
  SizeGuard size_guard_;
  bool played_ = false;  // a pass published frames: a looped replay's source that vanishes is retried
  image_transport::Publisher image_publisher_;
  ros::Publisher info_publisher_;
  std::unique_ptr<camera_info_manager::CameraInfoManager> info_manager_;

  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<diagnostic_updater::TopicDiagnostic> topic_diagnostic_;
  ros::WallTimer diagnostics_timer_;

  std::thread thread_;
  std::atomic<bool> running_{ false };
  std::mutex wake_mutex_;
  std::condition_variable wake_;

  // Shared between the capture thread and the diagnostics timer.
  std::mutex status_mutex_;
  std::string state_ = "starting";
  std::string last_error_;
  double expected_rate_ = 0.0;
  double min_rate_ = 0.0;
  double max_rate_ = 0.0;
  uint64_t published_ = 0;
  uint64_t rejected_ = 0;
  uint64_t reconnects_ = 0;
  std::string last_problem_;
  uint8_t problem_level_ = diagnostic_msgs::DiagnosticStatus::OK;
  Clock::time_point problem_time_;
};

}  // namespace gelsight_driver

#include <pluginlib/class_list_macros.hpp>
PLUGINLIB_EXPORT_CLASS(gelsight_driver::GelSightNodelet, nodelet::Nodelet)
