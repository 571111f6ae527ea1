// Modbus TCP projector client. One modbus_t guarded by a mutex (libmodbus contexts are not
// thread-safe); every network wait is bounded by the configured timeouts.
#include <cerrno>
#include <cstring>

#include <modbus/modbus.h>
#include <spdlog/spdlog.h>

#include "drivers/io/projector.h"

namespace pv {
namespace {

using Clock = std::chrono::steady_clock;

struct ModbusDeleter {
  void operator()(modbus_t* ctx) const {
    modbus_close(ctx);
    modbus_free(ctx);
  }
};
using ModbusPtr = std::unique_ptr<modbus_t, ModbusDeleter>;

void setTimeout(modbus_t* ctx, int ms, bool response) {
  const auto sec = static_cast<std::uint32_t>(ms / 1000);
  const auto usec = static_cast<std::uint32_t>((ms % 1000) * 1000);
  if (response) modbus_set_response_timeout(ctx, sec, usec);
  else modbus_set_byte_timeout(ctx, sec, usec);
}

class VirtualProjector final : public Projector {
 public:
  Expected<void> set(bool on) override {
    on_.store(on);
    switches_.fetch_add(1, std::memory_order_relaxed);
    return {};
  }
  ProjectorStats stats() const override { return {switches_.load(), 0, 0}; }
  std::string describe() const override { return "virtual coil"; }

 private:
  std::atomic<bool> on_{false};
  std::atomic<std::uint64_t> switches_{0};
};

class ModbusProjector final : public Projector {
 public:
  explicit ModbusProjector(ProjectorConfig config) : config_(std::move(config)) {}

  Expected<void> set(bool on) override {
    std::lock_guard lock(mutex_);
    if (auto ok = connectLocked(); !ok) {
      failures_.fetch_add(1, std::memory_order_relaxed);
      return ok;
    }
    if (modbus_write_bit(ctx_.get(), config_.coil, on ? 1 : 0) == 1) {
      switches_.fetch_add(1, std::memory_order_relaxed);
      backoffMs_ = 0;
      return {};
    }
    const std::string why = modbus_strerror(errno);
    failures_.fetch_add(1, std::memory_order_relaxed);
    // A Modbus exception means the module answered: the link is fine, the request is not.
    // Anything else (timeout, reset) drops the link so the next call reconnects.
    if (errno < MODBUS_ENOBASE) dropLocked();
    return fail(Errc::kProjector, describe() + ": switching coil " + std::to_string(config_.coil) + (on ? " on" : " off") +
                                      " failed: " + why);
  }

  ProjectorStats stats() const override { return {switches_.load(), failures_.load(), reconnects_.load()}; }

  std::string describe() const override {
    return "projector I/O module " + config_.host + ":" + std::to_string(config_.port) + " unit " +
           std::to_string(config_.unit);
  }

 private:
  Expected<void> connectLocked() {
    if (ctx_) return {};
    const auto now = Clock::now();
    if (now < retryAt_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(retryAt_ - now).count();
      return fail(Errc::kProjector, describe() + " is unreachable (" + lastError_ + "); next attempt in " +
                                        std::to_string(left) + " ms");
    }
    ModbusPtr ctx(modbus_new_tcp(config_.host.c_str(), config_.port));
    if (!ctx) return fail(Errc::kProjector, describe() + ": " + modbus_strerror(errno));
    modbus_set_slave(ctx.get(), config_.unit);
    // libmodbus bounds connect() by the response timeout too.
    setTimeout(ctx.get(), config_.timeoutMs, true);
    setTimeout(ctx.get(), config_.timeoutMs, false);
    if (modbus_connect(ctx.get()) != 0) {
      lastError_ = modbus_strerror(errno);
      backoffMs_ = backoffMs_ == 0 ? config_.reconnectMinMs : std::min(backoffMs_ * 2, config_.reconnectMaxMs);
      retryAt_ = now + std::chrono::milliseconds(backoffMs_);
      spdlog::warn("{}: connect failed: {} (retry in {} ms)", describe(), lastError_, backoffMs_);
      return fail(Errc::kProjector, describe() + " is unreachable: " + lastError_);
    }
    if (everConnected_) reconnects_.fetch_add(1, std::memory_order_relaxed);
    if (everConnected_) spdlog::info("{}: reconnected", describe());
    everConnected_ = true;
    ctx_ = std::move(ctx);
    return {};
  }

  void dropLocked() {
    ctx_.reset();
    lastError_ = "link lost";
    backoffMs_ = config_.reconnectMinMs;
    retryAt_ = Clock::now();  // the first reconnect is immediate; backoff grows on failures
  }

  ProjectorConfig config_;
  std::mutex mutex_;
  ModbusPtr ctx_;
  bool everConnected_ = false;
  int backoffMs_ = 0;
  Clock::time_point retryAt_{};
  std::string lastError_;
  std::atomic<std::uint64_t> switches_{0}, failures_{0}, reconnects_{0};
};

}  // namespace

std::unique_ptr<Projector> createVirtualProjector() { return std::make_unique<VirtualProjector>(); }

std::unique_ptr<Projector> createModbusProjector(const ProjectorConfig& config) {
  return std::make_unique<ModbusProjector>(config);
}

}  // namespace pv
