// The emulated drives' RPDO deadline (io::DeviceEmulator): when the master stops sending, a
// drive drops its torque and disables itself with EMCY 8250h; when RPDOs come back it sends
// EMCY 0000h and the master walks it to operation enabled again. CanMaster and DeviceEmulator
// run in this process on virtual buses, one cycle at a time, as exo_can_io and exo_sim would.

#include <unistd.h>

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "can/virtual_bus.hpp"
#include "config/config.hpp"
#include "io/bus_set.hpp"
#include "io/can_master.hpp"
#include "io/device_emulator.hpp"
#include "rt/clock.hpp"
#include "sim/sim_config.hpp"
#include "sim/simulator.hpp"

namespace exo::io {
namespace {

std::string source_path(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

class DriveRpdoDeadline : public ::testing::Test {
 protected:
  void SetUp() override {
    map_ = can::FrameMap::load_file(source_path("deploy/config/frame_map.yaml"));
    const config::Document physics =
        config::Document::load_file(source_path("deploy/config/sim_physics.yaml"));
    sim_ = std::make_unique<sim::Simulator>(sim::SimConfig::from_config(physics.root()));
    const std::string tag = "emu" + std::to_string(getpid());
    const std::string yaml = "buses:\n  actuators: {backend: virtual, virtual: {name: " + tag +
                             "_act}}\n  sensors: {backend: virtual, virtual: {name: " + tag +
                             "_sen}}\n";
    names_ = {tag + "_act", tag + "_sen"};
    const config::Document doc = config::Document::from_string(yaml, "<test>");
    device_buses_ = open_buses(
        BusSetConfig::from_config(doc.root().child("buses"), map_, can::MapRole::kDevices), map_);
    master_buses_ = open_buses(
        BusSetConfig::from_config(doc.root().child("buses"), map_, can::MapRole::kMaster), map_);
    devices_ = std::make_unique<DeviceEmulator>(map_, raw(device_buses_), *sim_);
    MasterConfig mc;
    mc.startup_grace_ms = 1000;
    master_ = std::make_unique<CanMaster>(map_, mc, raw(master_buses_));
  }
  void TearDown() override {
    devices_.reset();
    master_.reset();
    device_buses_.clear();
    master_buses_.clear();
    for (const std::string& n : names_) can::VirtualBus::unlink(n);
  }

  // Everything that reached the devices is handled at `now_ns`, then they tick.
  void devices_run(std::int64_t now_ns) {
    for (std::size_t b = 0; b < device_buses_.size(); ++b) {
      for (auto f = device_buses_[b]->receive(std::chrono::nanoseconds(0)); f;
           f = device_buses_[b]->receive(std::chrono::nanoseconds(0))) {
        devices_->on_frame(b, f.value(), now_ns);
      }
    }
    devices_->tick(now_ns);
  }
  // One 1 ms cycle of the master with `torque`, the devices answering; simulated time.
  void cycle(const JointVector& torque) {
    master_->send_commands_and_sync(torque, rt::now_ns());
    devices_run(t_ns_);
    (void)master_->collect(rt::now_ns() + 2'000'000);
    sim_->step(0.001);  // the truth shows what the drives apply after a step
    t_ns_ += 1'000'000;
  }
  bool all_enabled() const {
    for (std::size_t j = 0; j < kJoints; ++j) {
      if (!devices_->drive_torque_enabled(j)) return false;
    }
    return true;
  }
  // Runs cycles with `torque` until every drive is enabled (or 3 s of cycles).
  bool bring_up(const JointVector& torque) {
    for (int i = 0; i < 3000 && !(all_enabled() && master_->drives_enabled()); ++i) cycle(torque);
    return all_enabled() && master_->drives_enabled();
  }

  can::FrameMap map_;
  std::unique_ptr<sim::Simulator> sim_;
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<can::CanBus>> device_buses_, master_buses_;
  std::unique_ptr<DeviceEmulator> devices_;
  std::unique_ptr<CanMaster> master_;
  std::int64_t t_ns_ = 1'000'000'000;
};

TEST_F(DriveRpdoDeadline, MasterSilenceDisablesTheDrivesAndZeroesTheTorque) {
  devices_->set_rpdo_timeout(3'000'000);
  devices_->boot(t_ns_);
  master_->start(rt::now_ns());
  const JointVector torque = JointVector::Constant(5.0);
  ASSERT_TRUE(bring_up(torque)) << "the drives never reached operation enabled";
  for (int i = 0; i < 20; ++i) cycle(torque);
  ASSERT_NEAR(sim_->truth().torque_command_nm(0), 5.0, 0.1) << "the command did not arrive";

  // The master falls silent: the devices keep ticking at 0.5 ms.
  const std::int64_t last_cycle_ns = t_ns_ - 1'000'000;
  std::int64_t off_ns = -1;
  for (int i = 0; i < 20; ++i) {
    devices_run(t_ns_);
    if (off_ns < 0 && !devices_->drive_torque_enabled(0)) off_ns = t_ns_;
    t_ns_ += 500'000;
  }
  ASSERT_GE(off_ns, 0) << "the drive kept its torque with no master";
  EXPECT_GT(off_ns - last_cycle_ns, 3'000'000) << "disabled before the deadline";
  EXPECT_LE(off_ns - last_cycle_ns, 4'000'000) << "disabled late";
  EXPECT_EQ(devices_->counters().rpdo_timeouts, kJoints);
  sim_->step(0.001);
  for (std::size_t j = 0; j < kJoints; ++j) {
    EXPECT_EQ(sim_->truth().torque_command_nm(static_cast<Eigen::Index>(j)), 0.0) << "joint " << j;
    EXPECT_EQ(devices_->drive_state(j), can::Cia402State::kSwitchOnDisabled);
  }

  // The master is back: it reads the drives' EMCY 8250h (queued while it was away) and, in the
  // same cycle, the 0000h its first RPDO brings, then walks the drives to operation enabled
  // again (a faulted drive would wait for the operator's reset instead).
  const std::uint64_t emcy_before = master_->counters().emcy;
  for (int i = 0; i < 6; ++i) cycle(torque);
  EXPECT_EQ(master_->counters().emcy - emcy_before, 2 * kJoints)
      << "not one EMCY 8250h and one 0000h per drive";
  ASSERT_TRUE(bring_up(torque)) << "the drives did not come back";
  EXPECT_FALSE(master_->faulted()) << "EMCY 0000h did not clear the node's error";
  for (int i = 0; i < 5; ++i) cycle(torque);
  EXPECT_NEAR(sim_->truth().torque_command_nm(0), 5.0, 0.1);
}

TEST_F(DriveRpdoDeadline, RegularCyclesNeverTripIt) {
  devices_->set_rpdo_timeout(3'000'000);
  devices_->boot(t_ns_);
  master_->start(rt::now_ns());
  ASSERT_TRUE(bring_up(JointVector::Constant(2.0)));
  for (int i = 0; i < 2000; ++i) cycle(JointVector::Constant(2.0));
  EXPECT_EQ(devices_->counters().rpdo_timeouts, 0u);
  EXPECT_TRUE(all_enabled());
}

TEST_F(DriveRpdoDeadline, OffByDefault) {
  devices_->boot(t_ns_);
  master_->start(rt::now_ns());
  ASSERT_TRUE(bring_up(JointVector::Constant(2.0)));
  for (int i = 0; i < 20; ++i) cycle(JointVector::Constant(2.0));
  for (int i = 0; i < 20; ++i) {
    devices_run(t_ns_);
    t_ns_ += 500'000;
  }
  EXPECT_TRUE(all_enabled()) << "monitoring without a configured deadline";
  EXPECT_EQ(devices_->counters().rpdo_timeouts, 0u);
}

// The SYNC the drives went to zero torque at, exact: the process tests' bound on the safe state
// reads it from the ground truth, whose rows may skip SYNCs after a stall of exo_sim.
TEST_F(DriveRpdoDeadline, LastTorqueSyncIsTheNewestSyncWithANonZeroCommand) {
  devices_->boot(t_ns_);
  master_->start(rt::now_ns());
  EXPECT_EQ(devices_->counters().last_torque_sync, 0u);
  ASSERT_TRUE(bring_up(JointVector::Constant(3.0)));
  for (int i = 0; i < 5; ++i) cycle(JointVector::Constant(3.0));
  EXPECT_EQ(devices_->counters().last_torque_sync, devices_->counters().actuator_syncs)
      << "a SYNC with torque on every drive was not counted";
  JointVector one = JointVector::Zero();
  one[3] = -1.0;  // one drive is enough
  cycle(one);
  const std::uint64_t last = devices_->counters().actuator_syncs;
  EXPECT_EQ(devices_->counters().last_torque_sync, last);
  for (int i = 0; i < 4; ++i) cycle(JointVector::Zero());
  EXPECT_EQ(devices_->counters().actuator_syncs, last + 4);
  EXPECT_EQ(devices_->counters().last_torque_sync, last) << "a zero SYNC moved it";
}

}  // namespace
}  // namespace exo::io
