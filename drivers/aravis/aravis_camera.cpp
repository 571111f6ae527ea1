// Aravis back-end (GigE Vision and USB3 Vision through libaravis-0.8).
//
// Threading: doOpen/doStart/doStop/doClose run on the owner's thread, doTrigger/doGrab on
// the camera's acquisition thread, never at the same time (the contract in camera.h). All
// Aravis calls of one camera therefore come from one thread at a time; Aravis's own stream
// thread only fills the buffers we push and hands them back through pop. The control-lost
// signal is raised on Aravis's heartbeat thread: its handler only sets an atomic flag.
//
// Frames and triggers: every trigger() is queued with the time it was issued; each buffer
// the device sends (complete or not) answers the oldest queued trigger, a gap in the
// device's frame ids answers one per missing frame, and a buffer that started before the
// oldest queued trigger was issued answers none. So a frame is never tagged with the
// trigger of another exposure, even after a lost frame.
//
// Timestamps: Aravis stamps each buffer with the host's CLOCK_REALTIME at the arrival of the
// frame's first packet (arv_buffer_get_system_timestamp). We map it to CLOCK_MONOTONIC with
// the offset between the two clocks read when the buffer is popped. The device's own
// timestamp is not used: two cameras' clocks are not synchronised without PTP.
#include <arpa/inet.h>
#include <arv.h>

#include <array>
#include <ctime>
#include <optional>

#include "drivers/aravis/gobject_ptr.h"
#include "drivers/aravis/pixel_format.h"
#include "drivers/camera.h"

namespace pv {
namespace {

std::int64_t clockNs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Frames missing between two frame ids of a GigE Vision device: 16-bit block ids wrap from
// 65535 to 1 (0 is never used).
std::uint64_t frameIdGap(std::uint64_t last, std::uint64_t id) {
  if (id > last) return id - last - 1;
  if (last > 60000 && id < 5536) return (65535 - last) + (id - 1);
  return 0;  // the device restarted its counter
}

class AravisCamera final : public Camera {
 public:
  AravisCamera(std::string name, CameraConfig config, PixelLayout layout)
      : Camera(std::move(name), std::move(config)), layout_(std::move(layout)) {}
  ~AravisCamera() override { release(); }

 protected:
  Expected<void> doOpen() override;
  Expected<void> doStart() override;
  Expected<void> doTrigger(std::uint64_t triggerId, bool projectorOn) override;
  Expected<Frame> doGrab(std::chrono::milliseconds timeout) override;
  void doStop() override;
  void doClose() override { release(); }

 private:
  struct Pending {
    std::uint64_t triggerId = 0;
    bool projectorOn = false;
    std::int64_t issuedNs = 0;
  };

  Expected<void> connect();
  Expected<void> configure();
  Expected<void> configureGigE();
  Expected<void> createStream();
  Expected<Frame> frameFrom(ArvBuffer* buffer, std::int64_t hostNs);
  Expected<Frame> onTimeout(std::chrono::milliseconds timeout);
  bool deviceAnswers();
  void pullStreamStatistics();
  void accountFrameId(std::uint64_t frameId, std::int64_t hostNs);
  std::optional<Pending> answerTrigger(std::int64_t hostNs);
  void release();
  std::string who() const { return name() + " camera " + config().id; }
  Error error(const std::string& what, const GErrorBox& e) const {
    return Error{Errc::kCamera, who() + ": " + what + (e ? ": " + e.message() : std::string())};
  }
  static void onControlLost(ArvDevice*, gpointer self) {
    static_cast<AravisCamera*>(self)->controlLost_.store(true, std::memory_order_release);
  }

  PixelLayout layout_;
  GObjectPtr<ArvCamera> camera_;
  GObjectPtr<ArvStream> stream_;
  gulong controlLostHandler_ = 0;
  std::atomic<bool> controlLost_{false};
  bool gone_ = false;             // a control request failed: no more requests until reopen
  ArvBuffer* held_ = nullptr;     // behind the frame last returned; pushed back by the next grab
  cv::Mat converted_;             // Bayer -> gray target, allocated at open
  int width_ = 0, height_ = 0;
  std::size_t payload_ = 0;
  bool triggered_ = true;         // false in free run
  std::array<Pending, 16> pending_{};
  std::size_t pendingHead_ = 0, pendingSize_ = 0;
  bool haveFrameId_ = false;
  std::uint64_t lastFrameId_ = 0;
  int consecutiveTimeouts_ = 0;
  // Aravis's cumulative stream counters as last read, to add only what is new.
  guint64 arvUnderruns_ = 0, gvResent_ = 0, gvMissing_ = 0;
};

Expected<void> AravisCamera::connect() {
  GErrorBox e;
  camera_ = adoptGObject(arv_camera_new(config().id.c_str(), e.out()));
  in_addr ip{};
  if (!camera_ && inet_pton(AF_INET, config().id.c_str(), &ip) != 1) {
    // arv_camera_new matches device ids and addresses; fall back to the serial number.
    arv_update_device_list();
    for (unsigned i = 0; i < arv_get_n_devices() && !camera_; ++i) {
      const char* serial = arv_get_device_serial_nbr(i);
      if (serial && config().id == serial) camera_ = adoptGObject(arv_camera_new(arv_get_device_id(i), e.out()));
    }
  }
  if (!camera_) return std::unexpected(error("not found (device id, serial or IP address)", e));
  controlLostHandler_ =
      g_signal_connect(arv_camera_get_device(camera_.get()), "control-lost", G_CALLBACK(onControlLost), this);
  return {};
}

Expected<void> AravisCamera::configure() {
  ArvCamera* cam = camera_.get();
  GErrorBox e;
  arv_camera_set_pixel_format_from_string(cam, layout_.name.c_str(), e.out());
  if (e) return std::unexpected(error("pixel_format " + layout_.name + " refused", e));
  const CameraConfig& c = config();
  if (c.roiWidth > 0) {
    arv_camera_set_region(cam, c.roiX, c.roiY, c.roiWidth, c.roiHeight, e.out());
    if (e) return std::unexpected(error("roi refused", e));
  }
  int x = 0, y = 0;
  arv_camera_get_region(cam, &x, &y, &width_, &height_, e.out());
  if (e) return std::unexpected(error("reading the region failed", e));
  if (c.roiWidth > 0 && (width_ != c.roiWidth || height_ != c.roiHeight))
    return std::unexpected(error("roi " + std::to_string(c.roiWidth) + "x" + std::to_string(c.roiHeight) +
                                     " became " + std::to_string(width_) + "x" + std::to_string(height_) +
                                     " (the camera's increments)",
                                 e));
  if (c.exposureUs > 0) {
    arv_camera_set_exposure_time(cam, c.exposureUs, e.out());
    if (e) return std::unexpected(error("exposure_us refused", e));
  }
  if (c.gain >= 0) {
    arv_camera_set_gain(cam, c.gain, e.out());
    if (e) return std::unexpected(error("gain refused", e));
  }
  arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, e.out());
  if (e) return std::unexpected(error("continuous acquisition refused", e));
  triggered_ = c.trigger != "free";
  if (!triggered_) {
    arv_camera_clear_triggers(cam, e.out());
    if (!e && c.frameRate > 0) arv_camera_set_frame_rate(cam, c.frameRate, e.out());
  } else if (c.trigger == "software") {
    arv_camera_set_trigger(cam, "Software", e.out());
  } else {  // line0..line3 -> GenICam "Line0".."Line3"
    const std::string line = "Line" + c.trigger.substr(4);
    arv_camera_set_trigger(cam, line.c_str(), e.out());
  }
  if (e) return std::unexpected(error("trigger " + c.trigger + " refused", e));
  if (arv_camera_is_gv_device(cam))
    if (auto ok = configureGigE(); !ok) return ok;
  payload_ = arv_camera_get_payload(cam, e.out());
  if (e) return std::unexpected(error("reading the payload size failed", e));
  const std::size_t need = static_cast<std::size_t>(width_) * height_ * CV_ELEM_SIZE(layout_.cvType);
  if (payload_ < need) return std::unexpected(error("payload smaller than the image", e));
  return {};
}

Expected<void> AravisCamera::configureGigE() {
  GErrorBox e;
  if (config().packetSize > 0) {
    arv_camera_gv_set_packet_size(camera_.get(), config().packetSize, e.out());
    if (e) return std::unexpected(error("packet_size refused", e));
  } else {
    arv_camera_gv_auto_packet_size(camera_.get(), e.out());
    if (e) return std::unexpected(error("packet size negotiation failed", e));
  }
  return {};
}

Expected<void> AravisCamera::createStream() {
  GErrorBox e;
  stream_ = adoptGObject(arv_camera_create_stream(camera_.get(), nullptr, nullptr, e.out()));
  if (!stream_) return std::unexpected(error("creating the stream failed", e));
  if (ARV_IS_GV_STREAM(stream_.get())) {
    const CameraConfig& c = config();
    g_object_set(stream_.get(), "packet-resend",
                 c.packetResend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER, nullptr);
    if (c.packetTimeoutMs > 0) g_object_set(stream_.get(), "packet-timeout", guint(c.packetTimeoutMs * 1000), nullptr);
    if (c.frameRetentionMs > 0)
      g_object_set(stream_.get(), "frame-retention", guint(c.frameRetentionMs * 1000), nullptr);
    if (c.socketBufferBytes > 0)
      g_object_set(stream_.get(), "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                   gint(c.socketBufferBytes), nullptr);
    else
      g_object_set(stream_.get(), "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, nullptr);
  }
  for (int i = 0; i < config().bufferCount; ++i) arv_stream_push_buffer(stream_.get(), arv_buffer_new(payload_, nullptr));
  return {};
}

Expected<void> AravisCamera::doOpen() {
  controlLost_.store(false, std::memory_order_release);
  gone_ = false;
  if (auto ok = connect(); !ok) return ok;
  auto ok = configure();
  if (ok) ok = createStream();
  if (!ok) {
    release();
    return ok;
  }
  converted_ = layout_.bayerCode >= 0 ? cv::Mat(height_, width_, CV_8UC1) : cv::Mat();
  return {};
}

Expected<void> AravisCamera::doStart() {
  pendingSize_ = 0;
  haveFrameId_ = false;
  consecutiveTimeouts_ = 0;
  GErrorBox e;
  arv_camera_start_acquisition(camera_.get(), e.out());
  if (e) return std::unexpected(error("starting the acquisition failed", e));
  return {};
}

Expected<void> AravisCamera::doTrigger(std::uint64_t triggerId, bool projectorOn) {
  if (!triggered_) return fail(Errc::kState, who() + ": trigger() in free run (trigger: free)");
  if (controlLost_.load(std::memory_order_acquire) || gone_) return fail(Errc::kCamera, who() + " is lost");
  if (pendingSize_ == pending_.size()) {  // nobody grabs: the oldest trigger can no longer be told apart
    pendingHead_ = (pendingHead_ + 1) % pending_.size();
    --pendingSize_;
  }
  pending_[(pendingHead_ + pendingSize_) % pending_.size()] = {triggerId, projectorOn, clockNs(CLOCK_MONOTONIC)};
  ++pendingSize_;
  if (config().trigger != "software") return {};  // the I/O module pulses the line
  GErrorBox e;
  arv_camera_software_trigger(camera_.get(), e.out());
  if (e) {
    // The write already went through Aravis's GVCP retries: a failure means the device is
    // gone, and probing it again would only wait through the retries once more.
    --pendingSize_;
    gone_ = true;
    return std::unexpected(error("software trigger failed", e));
  }
  return {};
}

std::optional<AravisCamera::Pending> AravisCamera::answerTrigger(std::int64_t hostNs) {
  if (pendingSize_ == 0) return std::nullopt;
  const Pending p = pending_[pendingHead_];
  if (p.issuedNs > hostNs) return std::nullopt;  // this exposure started before that trigger
  pendingHead_ = (pendingHead_ + 1) % pending_.size();
  --pendingSize_;
  return p;
}

void AravisCamera::accountFrameId(std::uint64_t frameId, std::int64_t hostNs) {
  if (haveFrameId_) {
    const std::uint64_t gap = frameIdGap(lastFrameId_, frameId);
    if (gap > 0) {
      countDropped(gap);
      for (std::uint64_t i = 0; i < gap && triggered_; ++i) answerTrigger(hostNs);
    }
  }
  haveFrameId_ = true;
  lastFrameId_ = frameId;
}

void AravisCamera::pullStreamStatistics() {
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_.get(), &completed, &failures, &underruns);
  if (underruns > arvUnderruns_) countUnderruns(underruns - arvUnderruns_);
  arvUnderruns_ = underruns;
  if (ARV_IS_GV_STREAM(stream_.get())) {
    guint64 resent = 0, missing = 0;
    arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_.get()), &resent, &missing);
    if (resent > gvResent_) countResent(resent - gvResent_);
    if (missing > gvMissing_) countMissingPackets(missing - gvMissing_);
    gvResent_ = resent;
    gvMissing_ = missing;
  }
}

Expected<Frame> AravisCamera::doGrab(std::chrono::milliseconds timeout) {
  if (held_) {
    arv_stream_push_buffer(stream_.get(), held_);
    held_ = nullptr;
  }
  const std::int64_t deadline = clockNs(CLOCK_MONOTONIC) + timeout.count() * 1'000'000;
  for (;;) {
    if (controlLost_.load(std::memory_order_acquire)) {
      gone_ = true;
      return fail(Errc::kCamera, who() + ": control lost (no heartbeat answer)");
    }
    const std::int64_t left = deadline - clockNs(CLOCK_MONOTONIC);
    if (left <= 0) return onTimeout(timeout);
    // Pop in slices so that a control-lost signal ends the wait early.
    const guint64 sliceUs = static_cast<guint64>(std::min<std::int64_t>(left / 1000 + 1, 100'000));
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream_.get(), sliceUs);
    pullStreamStatistics();
    if (!buffer) continue;
    const std::int64_t realNow = clockNs(CLOCK_REALTIME), monoNow = clockNs(CLOCK_MONOTONIC);
    const std::int64_t hostNs = static_cast<std::int64_t>(arv_buffer_get_system_timestamp(buffer)) - realNow + monoNow;
    accountFrameId(arv_buffer_get_frame_id(buffer), hostNs);
    auto frame = frameFrom(buffer, hostNs);
    if (frame) {
      consecutiveTimeouts_ = 0;
      held_ = buffer;
      return frame;
    }
    countFailed();  // missing packets, timeout, size mismatch: dropped, its trigger answered
    if (triggered_) answerTrigger(hostNs);
    arv_stream_push_buffer(stream_.get(), buffer);
  }
}

Expected<Frame> AravisCamera::frameFrom(ArvBuffer* buffer, std::int64_t hostNs) {
  if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS) return fail(Errc::kCamera, "incomplete");
  if (arv_buffer_get_payload_type(buffer) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE) return fail(Errc::kCamera, "payload");
  std::size_t size = 0;
  const void* data = arv_buffer_get_image_data(buffer, &size);
  if (!data || arv_buffer_get_image_width(buffer) != width_ || arv_buffer_get_image_height(buffer) != height_ ||
      size < static_cast<std::size_t>(width_) * height_ * CV_ELEM_SIZE(layout_.cvType))
    return fail(Errc::kCamera, "size mismatch");
  Frame f;
  // Aravis hands the buffer to us until we push it back; the frame views it without a copy.
  cv::Mat raw(height_, width_, layout_.cvType, const_cast<void*>(data));
  if (layout_.bayerCode >= 0) {
    bayerToGray(raw, layout_.bayerCode, converted_);
    f.image = converted_;
  } else {
    f.image = raw;
  }
  f.sequence = arv_buffer_get_frame_id(buffer);
  f.timestampNs = hostNs;
  if (triggered_) {
    const auto p = answerTrigger(hostNs);
    if (!p) return fail(Errc::kCamera, "unsolicited");  // no trigger of ours: not our exposure
    f.triggerId = p->triggerId;
    f.projectorOn = p->projectorOn;
  }
  return f;
}

bool AravisCamera::deviceAnswers() {
  GErrorBox e;
  if (arv_camera_is_gv_device(camera_.get())) {
    guint32 value = 0;  // GigE Vision bootstrap register 0x0000 (version): one GVCP read
    arv_device_read_register(arv_camera_get_device(camera_.get()), 0x0000, &value, e.out());
  } else {
    arv_camera_get_integer(camera_.get(), "Width", e.out());
  }
  return !e;
}

Expected<Frame> AravisCamera::onTimeout(std::chrono::milliseconds timeout) {
  // The frame of the oldest trigger is overdue: it will not be matched any more.
  const std::int64_t now = clockNs(CLOCK_MONOTONIC);
  const bool frameDue = !triggered_ || (pendingSize_ > 0 && now - pending_[pendingHead_].issuedNs >= timeout.count() * 1'000'000);
  if (triggered_ && frameDue) {
    pendingHead_ = (pendingHead_ + 1) % pending_.size();
    --pendingSize_;
  }
  // A pulled cable may never raise control-lost: ask the device something.
  if (!deviceAnswers()) {
    gone_ = true;
    return fail(Errc::kCamera, who() + ": does not answer (no frame and no reply to a register read)");
  }
  if (frameDue && ++consecutiveTimeouts_ >= config().lostAfterTimeouts) {
    gone_ = true;
    return fail(Errc::kCamera, who() + ": no frame for " + std::to_string(consecutiveTimeouts_) +
                                   " consecutive waits (lost_after_timeouts)");
  }
  return fail(Errc::kTimeout, who() + ": no frame within " + std::to_string(timeout.count()) + " ms");
}

void AravisCamera::doStop() {
  if (!camera_) return;
  if (!gone_ && !controlLost_.load(std::memory_order_acquire)) {
    GErrorBox e;
    arv_camera_stop_acquisition(camera_.get(), e.out());
  }
  pendingSize_ = 0;
}

void AravisCamera::release() {
  if (held_) {
    g_object_unref(held_);
    held_ = nullptr;
  }
  stream_.reset();  // joins Aravis's stream thread and frees the buffers it still holds
  if (camera_ && controlLostHandler_) g_signal_handler_disconnect(arv_camera_get_device(camera_.get()), controlLostHandler_);
  controlLostHandler_ = 0;
  camera_.reset();
  arvUnderruns_ = gvResent_ = gvMissing_ = 0;
}

}  // namespace

Expected<std::unique_ptr<Camera>> createAravisCamera(const std::string& name, const CameraConfig& config) {
  auto layout = pixelLayout(config.pixelFormat);
  if (!layout) return std::unexpected(Error{Errc::kConfig, name + " camera " + config.id + ": " + layout.error().message});
  if (config.id.empty()) return fail(Errc::kConfig, name + " camera: id is empty (device id, serial or IP address)");
  return std::unique_ptr<Camera>(new AravisCamera(name, config, std::move(*layout)));
}

}  // namespace pv
