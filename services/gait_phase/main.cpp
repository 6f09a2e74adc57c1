/// exo_gait_phase: gait phase and the pilot's intent for every SensorFrame. See
/// gait_phase_service.hpp and `exo_gait_phase --help`.

#include "gait_phase_service.hpp"
#include "service/runner.hpp"

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_gait_phase";
  info.summary =
      "Gait phase of four coupled oscillators reset at heel strike (GaitPhase) and the pilot's\n"
      "intended joint angles from the SPGP intent model (IntentEstimate), one of each per\n"
      "SensorFrame with its seq and source stamp. IntentModel samples (from exo_learner) are\n"
      "validated and swapped in between cycles; until one is accepted, the intent is the\n"
      "measured joint angle q with fallback_variance_rad2 and model_id 0.";
  info.config_help =
      "  gait_phase:                     (every key optional; defaults in\n"
      "                                   deploy/config/gait_phase.yaml)\n"
      "    coupling: {kappa: 1.0, knee_phase_bias_rad: 0.0}           Eq. 12-13\n"
      "    reset: {time_constant_s: 0.03, max_rate_fraction: 0.6}     smooth Eq. 14\n"
      "    frequency: {nominal_period_s: 1.2, gain: 0.8, min_period_s: 0.6,\n"
      "                max_period_s: 2.0}                              Eq. 15, stride period\n"
      "    contacts: {debounce_s: 0.015}                              foot-switch debounce\n"
      "    events: {miss_tolerance: 0.35, stop_timeout_s: 2.0, start_steps: 2}\n"
      "    amplitude: {tau_s: 1.0, mu: 4.0, r0: [1, 1, 1, 1], standing_phase_decay_s: 0.3}\n"
      "    features: [prev_angle, cuff_force]   SPGP inputs (1-4 of prev_angle, cuff_force,\n"
      "                                         prev_velocity, partner_cuff_force); an\n"
      "                                         IntentModel must have input_dim = their count\n"
      "    fallback_variance_rad2: 0.25   variance reported with the fallback intent [rad^2]\n"
      "  learner_dds: {...}   keys as dds: a second participant for IntentModel (e.g. UDP from a\n"
      "                       learner on another host); absent: IntentModel on dds:\n"
      "  An IntentModel is rejected (counter models_rejected, one log line with the reason; the\n"
      "  model in use stays) when model_id is 0, num_inducing is outside 1..100, input_dim\n"
      "  differs from the feature count, a field has the wrong size, a value is not finite, a\n"
      "  scale or variance is not positive, or a Cholesky factor is not lower triangular with a\n"
      "  positive diagonal. Models are taken once per status period (status.period_s).\n"
      "  ServiceStatus counters: frames, heel_strikes, missed_heel_strikes, rejected_periods,\n"
      "  bad_stamps, models_accepted, models_rejected, rejected_frames (a non-finite q, qd or\n"
      "  cuff force, or a stamp <= 0: no output for it), stale_frames (seq repeated or up to 16\n"
      "  back: refused), seq_restarts (more than 16 back: exo_can_io restarted, taken); the\n"
      "  message names the gait state\n"
      "  (standing, walking, lost) and the model in use. State: configured until the first\n"
      "  SensorFrame, then active.\n";
  exo::gait_phase::GaitPhaseService service;
  return exo::service::run_service(argc, argv, info, service);
}
