#include <gtest/gtest.h>

#include <thread>

#include "drivers/io/io_module_sim.h"
#include "drivers/io/projector.h"

namespace pv {
namespace {

struct Module {
  explicit Module(int port = 0, int unit = -1) {
    IoModuleOptions o;
    o.port = port;
    o.unit = unit;
    auto s = IoModuleSim::listen(o);
    if (!s) return;
    sim = std::move(*s);
    thread = std::thread([this] {
      (void)sim->run(stop, [this](int coil, bool on) {
        std::lock_guard lock(mutex);
        switches.emplace_back(coil, on);
      });
    });
  }
  ~Module() { kill(); }
  void kill() {
    stop.store(true);
    if (thread.joinable()) thread.join();
    sim.reset();
  }
  std::vector<std::pair<int, bool>> seen() {
    std::lock_guard lock(mutex);
    return switches;
  }
  std::unique_ptr<IoModuleSim> sim;
  std::atomic<bool> stop{false};
  std::thread thread;
  std::mutex mutex;
  std::vector<std::pair<int, bool>> switches;
};

// The response timeout only bounds a wait for a module that is there: generous, because the
// module is a thread of this process and a loaded machine may not run it for a while (with
// 300 ms a busy build machine made a present module look dead). The failure cases below fail
// at once (connection refused, closed socket, exception reply) and do not wait for it.
ProjectorConfig configFor(int port, int coil = 3) {
  ProjectorConfig c;
  c.enabled = true;
  c.host = "127.0.0.1";
  c.port = port;
  c.coil = coil;
  c.timeoutMs = 10000;
  c.reconnectMinMs = 10;
  c.reconnectMaxMs = 40;
  return c;
}

}  // namespace

TEST(ModbusProjector, SwitchesTheConfiguredCoil) {
  Module m;
  ASSERT_TRUE(m.sim);
  auto p = createModbusProjector(configFor(m.sim->port()));
  ASSERT_TRUE(p->set(true));
  ASSERT_TRUE(p->set(false));
  // The module records a switch after it has replied: wait for it (bounded).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (m.seen().size() < 2 && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  const auto seen = m.seen();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], std::make_pair(3, true));
  EXPECT_EQ(seen[1], std::make_pair(3, false));
  EXPECT_EQ(p->stats().switches, 2u);
}

TEST(ModbusProjector, AnAbsentModuleIsAProjectorErrorAndItRecoversWhenTheModuleReturns) {
  int port = 0;
  {
    Module probe;  // find a free port, then free it again
    ASSERT_TRUE(probe.sim);
    port = probe.sim->port();
  }
  auto p = createModbusProjector(configFor(port));
  auto ok = p->set(true);
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kProjector);
  EXPECT_NE(ok.error().message.find(std::to_string(port)), std::string::npos) << ok.error().message;
  Module back(port);
  ASSERT_TRUE(back.sim) << "port " << port << " was taken meanwhile";
  // The backoff is 10..40 ms: retry until the client reconnects (bounded).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!p->set(true) && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  EXPECT_TRUE(p->set(false)) << "the client reconnected to the returned module";
  EXPECT_GE(p->stats().failures, 1u);
}

TEST(ModbusProjector, AModuleThatDiesMidRunGivesAnErrorNotAHang) {
  auto m = std::make_unique<Module>();
  ASSERT_TRUE(m->sim);
  auto p = createModbusProjector(configFor(m->sim->port()));
  ASSERT_TRUE(p->set(true));
  m.reset();  // the module goes away with the connection open
  auto ok = p->set(false);
  if (ok) ok = p->set(true);  // the first write may still reach a closing socket
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kProjector);
}

TEST(ModbusProjector, AWrongUnitIsRefusedByTheModule) {
  Module m(0, 5);
  ASSERT_TRUE(m.sim);
  ProjectorConfig c = configFor(m.sim->port());
  c.unit = 1;
  auto p = createModbusProjector(c);
  auto ok = p->set(true);
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kProjector);
  c.unit = 5;
  EXPECT_TRUE(createModbusProjector(c)->set(true));
}

}  // namespace pv
