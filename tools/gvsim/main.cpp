// pickvision-gvsim: a GigE Vision camera simulator serving scene bundles over real GVCP/GVSP,
// built on Aravis's ArvGvFakeCamera (docs/cameras.md). One process is one camera.
#include <arv.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "drivers/aravis/gobject_ptr.h"
#include "tools/gvsim/coil_reader.h"
#include "tools/gvsim/scene_sequence.h"

namespace {

std::atomic<bool> gStop{false};
void onSignal(int) { gStop.store(true); }

struct Server {
  pv::gvsim::SceneSequence* sequence = nullptr;
  std::optional<pv::gvsim::CoilReader> coil;     // read at each exposure (fake camera thread)
  std::optional<pv::gvsim::CoilReader> watcher;  // polled between exposures (watch thread)
  std::atomic<bool> offSeen{false};
  std::atomic<std::uint64_t> frames{0};
};

// Watches the coil between exposures, so that a camera not triggered while the projector is
// off still sees the scene change.
void watchCoil(Server& server) {
  while (!gStop.load()) {
    if (!server.watcher->read()) server.offSeen.store(true);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// Copies the scene image into the buffer in the pixel format the client chose, cropped at
// the buffer's offset (the client's ROI); pixels outside the scene image are black.
void writePixels(const cv::Mat& src, ArvBuffer* buffer, ArvPixelFormat format) {
  // The fake camera sized the buffer for its payload before calling us (it checks the
  // allocation); the size arv_buffer_get_data reports is what was received so far.
  std::size_t size = 0;
  auto* data = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
  const int x0 = arv_buffer_get_image_x(buffer), y0 = arv_buffer_get_image_y(buffer);
  const bool sixteen = format == ARV_PIXEL_FORMAT_MONO_16;
  const int channels = format == ARV_PIXEL_FORMAT_RGB_8_PACKED ? 3 : 1;
  const std::size_t bpp = sixteen ? 2 : static_cast<std::size_t>(channels);
  if (!data || w <= 0 || h <= 0) return;
  std::memset(data, 0, static_cast<std::size_t>(w) * h * bpp);
  for (int y = 0; y < h && y0 + y < src.rows; ++y) {
    std::uint8_t* row = data + static_cast<std::size_t>(y) * w * bpp;
    for (int x = 0; x < w && x0 + x < src.cols; ++x) {
      const int v16 = src.depth() == CV_16U ? src.at<std::uint16_t>(y0 + y, x0 + x) : src.at<std::uint8_t>(y0 + y, x0 + x) << 8;
      if (sixteen) {
        row[2 * x] = static_cast<std::uint8_t>(v16 & 0xff);  // GenICam Mono16 is little-endian
        row[2 * x + 1] = static_cast<std::uint8_t>(v16 >> 8);
      } else {
        for (int c = 0; c < channels; ++c) row[channels * x + c] = static_cast<std::uint8_t>(v16 >> 8);
      }
    }
  }
}

// Called by the fake camera's thread for every exposure.
void fillPattern(ArvBuffer* buffer, void* user, guint32, guint32, ArvPixelFormat format) {
  auto* server = static_cast<Server*>(user);
  const bool haveCoil = server->coil.has_value();
  const bool on = haveCoil && server->coil->read();
  const bool offSince = haveCoil && (server->offSeen.exchange(false) || !on);
  writePixels(server->sequence->next(haveCoil, on, offSince), buffer, format);
  server->frames.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pickvision-gvsim: a GigE Vision camera serving scene bundles (left or right camera)"};
  std::string scenesDir, role, address, serial, io;
  int unit = 1, coil = 0, lostPermille = 0, framesPerScene = 1;
  app.add_option("--scenes", scenesDir, "directory of scene bundles, served in name order, looping")->required();
  app.add_option("--role", role, "which camera of the pair")->required()->check(CLI::IsMember({"left", "right"}));
  app.add_option("--address", address, "IPv4 address to serve GVCP/GVSP on (must be configured on an interface)")
      ->required();
  app.add_option("--serial", serial, "device serial number (default GVSIM-L / GVSIM-R)");
  app.add_option("--io", io, "HOST:PORT of the Modbus TCP I/O module switching the projector");
  app.add_option("--unit", unit, "Modbus unit id of the I/O module")->check(CLI::Range(0, 247));
  app.add_option("--coil", coil, "projector coil of the I/O module")->check(CLI::Range(0, 65535));
  app.add_option("--lost-ratio", lostPermille, "GVSP packets dropped per thousand")->check(CLI::Range(0, 1000));
  app.add_option("--frames-per-scene", framesPerScene,
                 "without --io: frames served per scene (2 = pattern then gray for the left role)")
      ->check(CLI::Range(1, 1000));
  CLI11_PARSE(app, argc, argv);
  if (serial.empty()) serial = role == "left" ? "GVSIM-L" : "GVSIM-R";
  if (serial.size() >= 16) {
    std::fprintf(stderr, "pickvision-gvsim: --serial '%s' is longer than 15 characters\n", serial.c_str());
    return 2;
  }

  auto scenes = pv::gvsim::loadScenes(scenesDir);
  if (!scenes) {
    std::fprintf(stderr, "pickvision-gvsim: %s\n", scenes.error().describe().c_str());
    return 1;
  }
  const std::size_t nScenes = scenes->size();
  pv::gvsim::SceneSequence sequence(std::move(*scenes), role == "left" ? pv::gvsim::Role::kLeft : pv::gvsim::Role::kRight,
                                    framesPerScene);
  Server server;
  server.sequence = &sequence;
  if (!io.empty()) {
    auto reader = pv::gvsim::CoilReader::create(io, unit, coil);
    if (!reader) {
      std::fprintf(stderr, "pickvision-gvsim: %s\n", reader.error().describe().c_str());
      return 2;
    }
    server.coil.emplace(std::move(*reader));
    server.watcher.emplace(*pv::gvsim::CoilReader::create(io, unit, coil));
  }

  auto gv = pv::adoptGObject(arv_gv_fake_camera_new_full(address.c_str(), serial.c_str(), nullptr));
  if (!gv || !arv_gv_fake_camera_is_running(gv.get())) {
    std::fprintf(stderr,
                 "pickvision-gvsim: cannot serve on %s (is the address configured on an interface, and is UDP "
                 "port 3956 free on it?)\n",
                 address.c_str());
    return 1;
  }
  g_object_set(gv.get(), "gvsp-lost-ratio", lostPermille / 1000.0, nullptr);
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(gv.get());
  // Full frame = the scenes' image size, so a client that sets no ROI gets the whole image.
  const cv::Size size = sequence.size();
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, std::max(size.width, 1));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, std::max(size.height, 1));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, size.width);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, size.height);
  if (sequence.type() == CV_16UC1)
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT, ARV_PIXEL_FORMAT_MONO_16);
  arv_fake_camera_set_fill_pattern(fake, fillPattern, &server);
  // In trigger mode the fake camera looks for a trigger once per period of this frequency:
  // 1 kHz keeps the trigger latency (and so the stereo skew) under a millisecond.
  arv_fake_camera_set_trigger_frequency(fake, 1000.0);

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::thread watch;
  if (server.watcher) watch = std::thread([&server] { watchCoil(server); });
  // One line for whoever waits for the camera to be up (tests, scripts).
  std::printf("{\"address\": \"%s\", \"serial\": \"%s\", \"role\": \"%s\", \"scenes\": %zu, \"width\": %d, "
              "\"height\": %d}\n",
              address.c_str(), serial.c_str(), role.c_str(), nScenes, size.width, size.height);
  std::fflush(stdout);
  while (!gStop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // Stop the fake camera's thread before the server it calls back into goes away.
  arv_fake_camera_set_fill_pattern(fake, nullptr, nullptr);
  gv.reset();
  if (watch.joinable()) watch.join();
  std::fprintf(stderr, "pickvision-gvsim: served %llu frames\n", static_cast<unsigned long long>(server.frames.load()));
  return 0;
}
