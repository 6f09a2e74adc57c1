#include "can/cia402.hpp"

#include <gtest/gtest.h>

namespace exo::can {
namespace {

TEST(Cia402, DecodesEveryStateOfTheStatuswordTable) {
  // Patterns of CiA 402, with unrelated bits (voltage enabled, warning, remote, target
  // reached) set to show that they do not matter.
  const std::uint16_t noise = 0x0690;
  EXPECT_EQ(decode_statusword(0x0000 | noise), Cia402State::kNotReadyToSwitchOn);
  EXPECT_EQ(decode_statusword(0x0040 | noise), Cia402State::kSwitchOnDisabled);
  EXPECT_EQ(decode_statusword(0x0021 | noise), Cia402State::kReadyToSwitchOn);
  EXPECT_EQ(decode_statusword(0x0023 | noise), Cia402State::kSwitchedOn);
  EXPECT_EQ(decode_statusword(0x0027 | noise), Cia402State::kOperationEnabled);
  EXPECT_EQ(decode_statusword(0x0007 | noise), Cia402State::kQuickStopActive);
  EXPECT_EQ(decode_statusword(0x000F | noise), Cia402State::kFaultReactionActive);
  EXPECT_EQ(decode_statusword(0x0008 | noise), Cia402State::kFault);
  EXPECT_EQ(decode_statusword(0x0001), Cia402State::kUnknown);
  // A typical real drive: 0x1237 = operation enabled with voltage, remote, target reached.
  EXPECT_EQ(decode_statusword(0x1237), Cia402State::kOperationEnabled);
}

TEST(Cia402, StatuswordOfEachStateDecodesToIt) {
  for (Cia402State s :
       {Cia402State::kNotReadyToSwitchOn, Cia402State::kSwitchOnDisabled,
        Cia402State::kReadyToSwitchOn, Cia402State::kSwitchedOn, Cia402State::kOperationEnabled,
        Cia402State::kQuickStopActive, Cia402State::kFaultReactionActive, Cia402State::kFault}) {
    EXPECT_EQ(decode_statusword(statusword_of(s)), s) << to_string(s);
  }
}

TEST(Cia402, MasterWalksDeviceToOperationEnabledWithTheStandardCommands) {
  Cia402Master master;
  Cia402Device device;
  std::vector<std::uint16_t> sent;
  for (int cycle = 0; cycle < 10; ++cycle) {
    device.step();
    const std::uint16_t cw = master.step(device.statusword());
    sent.push_back(cw);
    device.on_controlword(cw);
  }
  EXPECT_EQ(device.state(), Cia402State::kOperationEnabled);
  EXPECT_TRUE(device.torque_enabled());
  // shutdown 0x06, switch on 0x07, enable operation 0x0F, and then it stays enabled.
  ASSERT_GE(sent.size(), 4U);
  EXPECT_EQ(sent[0], kCwShutdown);
  EXPECT_EQ(sent[1], kCwSwitchOn);
  EXPECT_EQ(sent[2], kCwEnableOperation);
  EXPECT_EQ(sent.back(), kCwEnableOperation);
}

TEST(Cia402, FaultNeedsAResetRequestAndARisingEdge) {
  Cia402Master master;
  Cia402Device device;
  const auto run = [&](int cycles) {
    for (int i = 0; i < cycles; ++i) {
      device.step();
      device.on_controlword(master.step(device.statusword()));
      master.on_sent();
    }
  };
  run(6);
  ASSERT_EQ(device.state(), Cia402State::kOperationEnabled);
  device.set_fault();
  EXPECT_EQ(device.state(), Cia402State::kFaultReactionActive);
  run(5);
  EXPECT_EQ(device.state(), Cia402State::kFault);  // no reset requested: stays in fault
  EXPECT_EQ(master.last_controlword(), kCwDisableVoltage);
  master.request_fault_reset();
  run(8);
  EXPECT_EQ(device.state(), Cia402State::kOperationEnabled);
  EXPECT_FALSE(master.fault_reset_pending());
}

// The default frame map sends the controlword every 8th SYNC: the drive sees one step() in
// eight. Before on_sent() the reset edge alternated on every step() and such a drive saw the
// same phase every time, so in half of the cases (by the cycle the request came in) a fault
// was never reset. Every phase of the request against the sending period is tried here.
TEST(Cia402, FaultResetReachesADriveThatGetsEveryEighthControlword) {
  for (int phase = 0; phase < 16; ++phase) {
    Cia402Master master;
    Cia402Device device;
    int cycle = 0;
    const auto run = [&](int cycles) {
      for (int i = 0; i < cycles; ++i, ++cycle) {
        device.step();
        const std::uint16_t cw = master.step(device.statusword());
        if (cycle % 8 == 0) {  // the controlword RPDO is due
          device.on_controlword(cw);
          master.on_sent();
        }
      }
    };
    run(64);
    ASSERT_EQ(device.state(), Cia402State::kOperationEnabled) << "phase " << phase;
    device.set_fault();
    run(16 + phase);
    ASSERT_EQ(device.state(), Cia402State::kFault) << "phase " << phase;
    master.request_fault_reset();
    run(80);
    EXPECT_EQ(device.state(), Cia402State::kOperationEnabled) << "phase " << phase;
    EXPECT_FALSE(master.fault_reset_pending()) << "phase " << phase;
  }
}

TEST(Cia402, DeviceIgnoresAHeldFaultResetBit) {
  Cia402Device device;
  device.step();
  device.set_fault();
  device.step();
  ASSERT_EQ(device.state(), Cia402State::kFault);
  device.on_controlword(kCwFaultReset);
  EXPECT_EQ(device.state(), Cia402State::kSwitchOnDisabled);
  device.set_fault();
  device.step();
  device.on_controlword(kCwFaultReset);  // still high: no edge
  EXPECT_EQ(device.state(), Cia402State::kFault);
}

TEST(Cia402, QuickStopAndDisableGoals) {
  Cia402Master master;
  Cia402Device device;
  const auto run = [&](int cycles) {
    for (int i = 0; i < cycles; ++i) {
      device.step();
      device.on_controlword(master.step(device.statusword()));
      master.on_sent();
    }
  };
  run(6);
  master.set_goal(Cia402Goal::kQuickStop);
  run(2);
  EXPECT_EQ(device.state(), Cia402State::kQuickStopActive);
  master.set_goal(Cia402Goal::kOperationEnabled);
  run(8);
  EXPECT_EQ(device.state(), Cia402State::kOperationEnabled);
  master.set_goal(Cia402Goal::kSwitchedOn);
  run(2);
  EXPECT_EQ(device.state(), Cia402State::kSwitchedOn);
  master.set_goal(Cia402Goal::kSwitchOnDisabled);
  run(2);
  EXPECT_EQ(device.state(), Cia402State::kSwitchOnDisabled);
}

TEST(Cia402, DeviceTransitionsFollowTheCommandTable) {
  Cia402Device d;
  d.on_controlword(kCwShutdown);  // not ready: commands are ignored until transition 1
  EXPECT_EQ(d.state(), Cia402State::kNotReadyToSwitchOn);
  d.step();
  EXPECT_EQ(d.state(), Cia402State::kSwitchOnDisabled);
  d.on_controlword(kCwEnableOperation);  // not allowed from switch on disabled
  EXPECT_EQ(d.state(), Cia402State::kSwitchOnDisabled);
  d.on_controlword(kCwShutdown);
  EXPECT_EQ(d.state(), Cia402State::kReadyToSwitchOn);
  d.on_controlword(kCwEnableOperation);  // 3 + 4 at once
  EXPECT_EQ(d.state(), Cia402State::kOperationEnabled);
  d.on_controlword(kCwDisableOperation);  // 5
  EXPECT_EQ(d.state(), Cia402State::kSwitchedOn);
  d.on_controlword(kCwShutdown);  // 6
  EXPECT_EQ(d.state(), Cia402State::kReadyToSwitchOn);
  d.on_controlword(kCwQuickStop);  // 7
  EXPECT_EQ(d.state(), Cia402State::kSwitchOnDisabled);
}

}  // namespace
}  // namespace exo::can
