#pragma once
/// exo_sim: the simulated exoskeleton and pilot, playing every CAN node on the buses of the
/// frame map, in real time against CLOCK_MONOTONIC. A thin adapter around sim::Simulator
/// (physics) and io::DeviceEmulator (CANopen nodes); it writes the ground-truth CSV on an
/// ordinary thread and injects the configured faults.

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "can/frame_map.hpp"
#include "fault_schedule.hpp"
#include "faulty_bus.hpp"
#include "io/bus_set.hpp"
#include "io/device_emulator.hpp"
#include "rt/spsc_queue.hpp"
#include "service/service.hpp"
#include "sim/ground_truth_log.hpp"
#include "sim/simulator.hpp"

namespace exo::sim_service {

struct SimServiceConfig {
  std::string physics_path;
  sim::SimConfig physics;
  std::string frame_map_path;
  can::FrameMap frame_map;
  io::BusSetConfig buses;
  std::string ground_truth_csv;        ///< "" = no log
  double ground_truth_rate_hz = 1000;  ///< rows per second
  std::vector<FaultEvent> faults;
  /// The drives' RPDO deadline (io::DeviceEmulator): torque off and disabled when the master
  /// sends nothing for this long [ms]; 0: not monitored.
  double drive_rpdo_timeout_ms = 10.0;  // above this VM's worst exo_can_io stalls (3 ms tripped)

  static SimServiceConfig from_config(const config::Node& root,
                                      const std::map<std::string, std::string>& options);
};

class SimService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override;
  void configure(service::Context& ctx) override;
  service::LoopSpec loop_spec() const override;
  void activate() override;
  std::int64_t update(std::int64_t now_ns) noexcept override;
  void report() override;
  void shutdown() noexcept override;

 private:
  /// Integrates to now_ns, writing the ground-truth rows due on the way.
  void step_to(std::int64_t now_ns) noexcept;
  void advance_to(std::int64_t t_ns) noexcept;
  void apply_faults(std::int64_t now_ns) noexcept;
  void writer_loop();

  SimServiceConfig config_;
  std::shared_ptr<spdlog::logger> logger_;
  service::StatusBoard* status_ = nullptr;
  logging::RtLog* rt_log_ = nullptr;

  std::unique_ptr<sim::Simulator> sim_;
  std::vector<std::unique_ptr<can::CanBus>> buses_;  // each a FaultyBus around the real bus
  std::vector<FaultyBus*> faulty_;                   // the same objects, for the bus faults
  std::unique_ptr<io::DeviceEmulator> devices_;

  bool booted_ = false;
  std::int64_t start_ns_ = 0;
  std::int64_t last_step_ns_ = 0;
  std::int64_t next_row_ns_ = 0;
  std::int64_t row_period_ns_ = 1'000'000;
  std::size_t next_fault_ = 0;

  // Ground truth: real-time thread -> queue -> writer thread -> CSV.
  rt::SpscQueue<sim::GroundTruth, 4096> truth_queue_;
  std::atomic<std::uint64_t> truth_dropped_{0};
  std::unique_ptr<sim::GroundTruthLog> truth_log_;
  std::atomic<bool> writer_stop_{false};
  std::thread writer_;

  std::atomic<std::uint64_t>* c_frames_in_ = nullptr;
  std::atomic<std::uint64_t>* c_frames_out_ = nullptr;
  std::atomic<std::uint64_t>* c_syncs_ = nullptr;
  std::atomic<std::uint64_t>* c_faults_ = nullptr;
  std::atomic<std::uint64_t>* c_truth_rows_dropped_ = nullptr;
  std::atomic<std::uint64_t>* c_send_failures_ = nullptr;
  std::atomic<std::uint64_t>* c_frames_dropped_ = nullptr;
  std::atomic<std::uint64_t>* c_frames_dropped_in_ = nullptr;
  std::atomic<std::uint64_t>* c_frames_corrupted_ = nullptr;
  std::atomic<std::uint64_t>* c_rpdo_timeouts_ = nullptr;
};

}  // namespace exo::sim_service
