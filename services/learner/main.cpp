/// exo_learner: online learning of the RMP policy (PI^2 family) and of the SPGP intent model.
/// See learner_service.hpp, rollout_planner.hpp and `exo_learner --help`.

#include "learner_service.hpp"
#include "service/runner.hpp"

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_learner";
  info.summary =
      "Learns the trajectory policy online and the pilot's intent model. Subscribes CycleRecord\n"
      "(one rollout per gait cycle of a leg) and publishes Policy: for each leg the next rollout\n"
      "of that leg's search (shape and gain weights per cycle, goals per sequence of cycles), or\n"
      "the mean when exploration is off; a leg's distribution is updated after K rollouts.\n"
      "Records whose policy_id/rollout_id is not what it sent are discarded and counted. Every\n"
      "Policy is checked with the trajectory service's PolicyValidator (from the motion section)\n"
      "before it is sent. From the same records it trains the SPGP intent model on its own\n"
      "thread and publishes IntentModel. The learning state is checkpointed atomically after\n"
      "every update and at shutdown, and resumed at start.";
  info.options = {
      {"fresh", "", "ignore the checkpoint and start learning over"},
      {"train-from", "RECORDING",
       "learn offline from an exo_record file (its CycleRecord and\n"
       "                       Policy topics) into learner.checkpoint_file, print a JSON\n"
       "                       summary line and exit 0, without joining the domain; the\n"
       "                       online learner then resumes from that checkpoint. Starts from\n"
       "                       the checkpoint unless --fresh. Moves each leg's mean to the\n"
       "                       PI^2-weighted average of the recorded rollouts (costed with\n"
       "                       this configuration) and fills the SPGP data window; goals and\n"
       "                       exploration are not learned offline (docs/learning.md). Exit 1\n"
       "                       when the file cannot be read or holds no CycleRecord; a signal\n"
       "                       ends it before the checkpoint is written (the old one stays)"}};
  info.config_help =
      "  motion: {...}          the trajectory service's motion section (basis counts, gains,\n"
      "                         bounds, recorder): sizes the parameter vector and is the box\n"
      "                         every Policy is validated against. Give it here, or:\n"
      "  learner:\n"
      "    motion_file: FILE    read the motion: section of this file (e.g. trajectory.yaml;\n"
      "                         relative to the config file) instead, so both services share it\n"
      "    explore: true        false: publish the mean policy only (no rollouts, no updates)\n"
      "    start_policy: trajectory  (with motion_file; else flat) learn from the policy\n"
      "                         exo_trajectory starts with, chosen from that file as it chooses\n"
      "                         it (the pilot's saved policy, else its default: imitation of the\n"
      "                         gait profile); flat: shape 0, goals initial_goal_rad\n"
      "    initial_goal_rad: [0, 0, 0, 0]  goals of the flat start (start_policy: flat only)\n"
      "    time_structure: true  give PI^2-style updaters the basis activations over the\n"
      "                         recorder's points (records must have motion.recorder.points)\n"
      "    lost_after_cycles: 4  a rollout not back after this many further cycles of its leg\n"
      "                         never ran: withdrawn and proposed again (rollouts_lost)\n"
      "    policy_history: 64   published policies remembered to match records against\n"
      "    checkpoint_file: \"\"  learning state, written atomically after every update and at\n"
      "                         shutdown, resumed at start (\"\": none); --fresh ignores it\n"
      "    progress_file: \"\"    JSON lines, one per update (\"\": none; truncated on a fresh\n"
      "                         start, appended to on resume)\n"
      "    learning:            the policy learner (docs/learning.md, \"Configuration keys\"):\n"
      "      joints, seed, sigma, cycles_per_sequence, learn_goal, exploration: {shape_rad,\n"
      "      gain_nm_per_rad, goal_rad}, bounds: {mode: clip | resample, max_resamples},\n"
      "      control_weight, shape_gain: {algorithm, rollouts_per_update, ...}, goal: {...},\n"
      "      cost: {w_gain, w_acc, w_via, w_terminal, w_force, joints, via_reference,\n"
      "      via_points}. n_basis, initial_gain_nm_per_rad and the bounds' ranges come from\n"
      "      motion: and are refused here. One learner per leg (seed + leg).\n"
      "    intent:              SPGP intent model trained from the records\n"
      "      enabled: true\n"
      "      features: [prev_angle, cuff_force]  must equal exo_gait_phase's gait_phase.features\n"
      "                         (prev_velocity is refused: records carry no velocity)\n"
      "      window_points: 2000  newest (x, q_k) pairs kept per joint\n"
      "      min_points: 200      pairs per joint before the first training\n"
      "      train_every_cycles: 20  new leg cycles between trainings\n"
      "      training: {num_inducing: 50, max_iterations, ...}  spgp::TrainingOptions\n"
      "  Progress: one log line per update (event=update: update number, leg, mean cost, best\n"
      "  cost, sigma, exploration, seconds per update) and the progress_file line.\n"
      "  ServiceStatus counters: records, rollouts, updates, mean_cycles,\n"
      "  discarded_unknown_policy, discarded_rollout_mismatch, discarded_stale,\n"
      "  discarded_bad_cycle, rollouts_lost, policies_published, policies_refused,\n"
      "  models_published, training_failures, checkpoint_failures.\n"
      "  A checkpoint that cannot be read or does not fit the configuration stops the start\n"
      "  (exit 1, the message names the file); --fresh starts over.\n";
  exo::learner::LearnerService service;
  return exo::service::run_service(argc, argv, info, service);
}
