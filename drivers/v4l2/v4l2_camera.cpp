// V4L2 back-end (UVC webcams, v4l2loopback, vivid): mmap streaming with VIDIOC_REQBUFS,
// QBUF/DQBUF and poll().
//
// UVC cameras run free: there is no exposure trigger. With `trigger: free` frames carry
// trigger id 0 and a stereo pair is matched by timestamp (drivers/pairing.h). With
// `trigger: software` a trigger() is answered by the first frame whose exposure timestamp is
// later than the trigger, so the daemon's triggered scene sequence works unchanged; the pair
// tolerance must then allow for up to one frame period between the two cameras.
//
// Timestamps: the driver's buffer timestamp when it is CLOCK_MONOTONIC
// (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, the case for uvcvideo, vivid and v4l2loopback), else
// the host's CLOCK_MONOTONIC at dequeue. Sequence gaps are counted as dropped frames.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <vector>

#include "drivers/camera.h"
#include "drivers/v4l2/v4l2_formats.h"

namespace pv {
namespace {

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ioctl(fd, request, arg);
  while (r == -1 && errno == EINTR);
  return r;
}

class V4l2Camera final : public Camera {
 public:
  V4l2Camera(std::string name, CameraConfig config, V4l2Format format)
      : Camera(std::move(name), std::move(config)), format_(format) {}
  ~V4l2Camera() override {
    doStop();
    release();
  }

 protected:
  Expected<void> doOpen() override;
  Expected<void> doStart() override;
  Expected<void> doTrigger(std::uint64_t triggerId, bool projectorOn) override;
  Expected<Frame> doGrab(std::chrono::milliseconds timeout) override;
  void doStop() override;
  void doClose() override { release(); }

 private:
  struct Mapping {
    void* data = MAP_FAILED;
    std::size_t length = 0;
  };
  struct Pending {
    std::uint64_t triggerId = 0;
    bool projectorOn = false;
    std::int64_t issuedNs = 0;
  };

  Expected<void> setFormat();
  Expected<void> mapBuffers();
  Expected<Frame> lost(const std::string& what);
  void release();
  std::string who() const { return name() + " camera " + config().id; }
  Error sysError(const std::string& what, int err) const {
    return Error{Errc::kCamera, who() + ": " + what + ": " + std::strerror(err)};
  }

  V4l2Format format_;
  int fd_ = -1;
  std::vector<Mapping> buffers_;
  bool streaming_ = false;
  int width_ = 0, height_ = 0, bytesPerLine_ = 0;
  cv::Mat out_;
  bool triggered_ = false;
  std::array<Pending, 16> pending_{};
  std::size_t pendingHead_ = 0, pendingSize_ = 0;
  bool haveSequence_ = false;
  std::uint32_t lastSequence_ = 0;
  int consecutiveTimeouts_ = 0;
};

Expected<void> V4l2Camera::doOpen() {
  fd_ = ::open(config().id.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) return std::unexpected(sysError("cannot open the video device", errno));
  v4l2_capability cap{};
  if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
    const int err = errno;
    release();
    return std::unexpected(sysError("not a V4L2 device (VIDIOC_QUERYCAP)", err));
  }
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
    release();
    return fail(Errc::kCamera, who() + ": not a streaming video capture device");
  }
  auto ok = setFormat();
  if (ok) ok = mapBuffers();
  if (!ok) {
    release();
    return ok;
  }
  out_.create(height_, width_, v4l2OutputType(format_));
  triggered_ = config().trigger != "free";
  return {};
}

Expected<void> V4l2Camera::setFormat() {
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_G_FMT, &fmt) < 0) return std::unexpected(sysError("VIDIOC_G_FMT", errno));
  if (config().roiWidth > 0) {  // UVC has no ROI: the size selects a sensor mode
    fmt.fmt.pix.width = static_cast<std::uint32_t>(config().roiWidth);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(config().roiHeight);
  }
  fmt.fmt.pix.pixelformat = v4l2Fourcc(format_);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) return std::unexpected(sysError("VIDIOC_S_FMT", errno));
  if (fmt.fmt.pix.pixelformat != v4l2Fourcc(format_))
    return fail(Errc::kCamera, who() + ": the device does not deliver pixel_format " + v4l2FormatName(format_));
  width_ = static_cast<int>(fmt.fmt.pix.width);
  height_ = static_cast<int>(fmt.fmt.pix.height);
  bytesPerLine_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  if (bytesPerLine_ == 0) bytesPerLine_ = width_ * (format_ == V4l2Format::kGrey ? 1 : 2);
  if (config().roiWidth > 0 && (width_ != config().roiWidth || height_ != config().roiHeight))
    return fail(Errc::kCamera, who() + ": the device offers " + std::to_string(width_) + "x" + std::to_string(height_) +
                                   " instead of the roi size");
  if (config().frameRate > 0) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(config().frameRate * 1000);
    if (xioctl(fd_, VIDIOC_S_PARM, &parm) < 0) return std::unexpected(sysError("frame_rate (VIDIOC_S_PARM)", errno));
  }
  return {};
}

Expected<void> V4l2Camera::mapBuffers() {
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(config().bufferCount);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0) return std::unexpected(sysError("VIDIOC_REQBUFS", errno));
  if (req.count < 2) return fail(Errc::kCamera, who() + ": the driver granted fewer than 2 buffers");
  buffers_.resize(req.count);
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &buf) < 0) return std::unexpected(sysError("VIDIOC_QUERYBUF", errno));
    void* p = mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (p == MAP_FAILED) return std::unexpected(sysError("mmap", errno));
    buffers_[i] = {p, buf.length};
  }
  return {};
}

Expected<void> V4l2Camera::doStart() {
  for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (xioctl(fd_, VIDIOC_QBUF, &buf) < 0) return std::unexpected(sysError("VIDIOC_QBUF", errno));
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) return std::unexpected(sysError("VIDIOC_STREAMON", errno));
  streaming_ = true;
  pendingSize_ = 0;
  haveSequence_ = false;
  consecutiveTimeouts_ = 0;
  return {};
}

Expected<void> V4l2Camera::doTrigger(std::uint64_t triggerId, bool projectorOn) {
  if (!triggered_) return fail(Errc::kState, who() + ": trigger() in free run (trigger: free)");
  if (pendingSize_ == pending_.size()) {
    pendingHead_ = (pendingHead_ + 1) % pending_.size();
    --pendingSize_;
  }
  pending_[(pendingHead_ + pendingSize_) % pending_.size()] = {triggerId, projectorOn, monotonicNs()};
  ++pendingSize_;
  return {};
}

Expected<Frame> V4l2Camera::lost(const std::string& what) {
  return fail(Errc::kCamera, who() + ": " + what);
}

Expected<Frame> V4l2Camera::doGrab(std::chrono::milliseconds timeout) {
  const std::int64_t deadline = monotonicNs() + timeout.count() * 1'000'000;
  for (;;) {
    const std::int64_t left = deadline - monotonicNs();
    if (left <= 0) {
      if (++consecutiveTimeouts_ >= config().lostAfterTimeouts)
        return lost("no frame for " + std::to_string(consecutiveTimeouts_) + " consecutive waits");
      return fail(Errc::kTimeout, who() + ": no frame within " + std::to_string(timeout.count()) + " ms");
    }
    pollfd p{fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(left / 1'000'000) + 1);
    if (n < 0 && errno != EINTR) return lost(std::string("poll: ") + std::strerror(errno));
    if (n <= 0) continue;
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) return lost("the device went away (poll error)");
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &buf) < 0) {
      if (errno == EAGAIN) continue;
      return lost(std::string("VIDIOC_DQBUF: ") + std::strerror(errno));
    }
    const std::int64_t ts = (buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC
                                ? static_cast<std::int64_t>(buf.timestamp.tv_sec) * 1'000'000'000 +
                                      static_cast<std::int64_t>(buf.timestamp.tv_usec) * 1000
                                : monotonicNs();
    if (haveSequence_ && buf.sequence > lastSequence_ + 1) countDropped(buf.sequence - lastSequence_ - 1);
    haveSequence_ = true;
    lastSequence_ = buf.sequence;
    Expected<void> converted = fail(Errc::kCamera, "corrupt buffer");
    if (!(buf.flags & V4L2_BUF_FLAG_ERROR) && buf.index < buffers_.size())
      converted = convertV4l2(format_, static_cast<const std::uint8_t*>(buffers_[buf.index].data), buf.bytesused,
                              width_, height_, bytesPerLine_, out_);
    // The image is copied out, so the buffer goes straight back to the driver.
    if (xioctl(fd_, VIDIOC_QBUF, &buf) < 0) return lost(std::string("VIDIOC_QBUF: ") + std::strerror(errno));
    if (!converted) {
      countFailed();
      continue;
    }
    Frame f;
    if (triggered_) {
      // The first frame exposed after the oldest trigger answers it; earlier ones are not ours.
      if (pendingSize_ == 0 || pending_[pendingHead_].issuedNs > ts) continue;
      f.triggerId = pending_[pendingHead_].triggerId;
      f.projectorOn = pending_[pendingHead_].projectorOn;
      pendingHead_ = (pendingHead_ + 1) % pending_.size();
      --pendingSize_;
    }
    consecutiveTimeouts_ = 0;
    f.image = out_;
    f.sequence = buf.sequence;
    f.timestampNs = ts;
    return f;
  }
}

void V4l2Camera::doStop() {
  if (fd_ < 0 || !streaming_) return;
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  xioctl(fd_, VIDIOC_STREAMOFF, &type);
  streaming_ = false;
  pendingSize_ = 0;
}

void V4l2Camera::release() {
  for (auto& m : buffers_)
    if (m.data != MAP_FAILED) munmap(m.data, m.length);
  buffers_.clear();
  if (fd_ >= 0) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    xioctl(fd_, VIDIOC_REQBUFS, &req);  // count 0 frees the driver's buffers
    ::close(fd_);
  }
  fd_ = -1;
  streaming_ = false;
}

}  // namespace

Expected<std::unique_ptr<Camera>> createV4l2Camera(const std::string& name, const CameraConfig& config) {
  auto format = v4l2FormatFromName(config.pixelFormat);
  if (!format) return std::unexpected(Error{Errc::kConfig, name + " camera " + config.id + ": " + format.error().message});
  if (config.id.empty()) return fail(Errc::kConfig, name + " camera: id is empty (a device path such as /dev/video0)");
  return std::unique_ptr<Camera>(new V4l2Camera(name, config, *format));
}

}  // namespace pv
