#include "offline_training.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/json_number.hpp"
#include "dds/qos.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "intent_data.hpp"
#include "learning/path_integral.hpp"
#include "payload.hpp"
#include "record_input.hpp"
#include "recording.hpp"
#include "rollout_planner.hpp"
#include "samples.hpp"

namespace exo::learner {

namespace {

// Decodes a recorded payload with the IDL's type support; false when it does not decode.
template <typename PubSub>
bool decode(std::vector<std::uint8_t>& bytes, typename PubSub::type& out) {
  PubSub type;
  return record::decode_payload(type, bytes, out);
}

// Index of `topic` in the file, checking its recorded type; -1 when absent.
int topic_index(const std::vector<record::RecordedTopic>& topics, const std::string& name,
                const std::string& type, const std::string& path) {
  for (std::size_t i = 0; i < topics.size(); ++i) {
    if (topics[i].name != name) continue;
    if (topics[i].type != type) {
      throw std::runtime_error(path + ": topic " + name + " is recorded as type " + topics[i].type +
                               ", not " + type);
    }
    return static_cast<int>(i);
  }
  return -1;
}

// The shape and gain weights a leg learner's theta holds, taken from the policy that ran.
// False when a learned joint's sizes do not fit the layout.
bool theta_of(const motion::Policy& policy, const learning::PolicyLayout& layout,
              Eigen::VectorXd& theta) {
  theta.resize(layout.dim());
  const auto ns = static_cast<Eigen::Index>(layout.n_shape());
  const auto ng = static_cast<Eigen::Index>(layout.n_gain());
  for (std::size_t j = 0; j < kJoints; ++j) {
    const Eigen::Index so = layout.shape_offset(j);
    if (so < 0) continue;
    const motion::JointPolicy& jp = policy.joints[j];
    if (jp.shape_weights.size() != ns || jp.gain_weights.size() != ng) return false;
    theta.segment(so, ns) = jp.shape_weights;
    theta.segment(layout.gain_offset(j), ng) = jp.gain_weights;
  }
  return theta.allFinite();
}

struct Sample {
  Eigen::VectorXd theta;
  double cost = 0.0;
};

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

OfflineResult train_from_recording(const LearnerServiceConfig& config,
                                   const std::optional<LearnerCheckpoint>& start,
                                   const std::string& path) {
  OfflineResult result;
  OfflineSummary& sum = result.summary;
  sum.recording = path;

  record::RecordingReader reader = record::RecordingReader::open(path);
  const int cycle_topic =
      topic_index(reader.topics(), dds::topics::kCycleRecord, "exo::CycleRecord", path);
  const int policy_topic = topic_index(reader.topics(), dds::topics::kPolicy, "exo::Policy", path);
  if (cycle_topic < 0) {
    throw std::runtime_error(path + ": no " + std::string(dds::topics::kCycleRecord) +
                             " recorded (record it: exo_record --topics CycleRecord,Policy)");
  }

  // Every record first: a Policy may be recorded after the records of its rollouts (two
  // topics, one recorder thread each).
  std::map<std::uint32_t, motion::Policy> policies;
  std::vector<RecordInput> records;
  exo::CycleRecord cycle_sample;
  exo::Policy policy_sample;
  while (std::optional<record::Record> r = reader.next()) {
    ++sum.records;
    const int topic = static_cast<int>(r->topic);
    if (topic == cycle_topic) {
      ++sum.cycle_records;
      if (!decode<exo::CycleRecordPubSubType>(r->payload, cycle_sample)) {
        ++sum.undecodable;
        continue;
      }
      records.push_back(to_record_input(cycle_sample));
    } else if (topic == policy_topic) {
      ++sum.policies;
      motion::Policy p;
      if (!decode<exo::PolicyPubSubType>(r->payload, policy_sample) ||
          !trajectory::from_policy_sample(policy_sample, p)) {
        ++sum.undecodable;
        continue;
      }
      policies[p.policy_id] = p;
    } else {
      ++sum.other;
    }
  }
  sum.damaged = reader.damaged();
  if (records.empty()) {
    throw std::runtime_error(path + ": no " + std::string(dds::topics::kCycleRecord) +
                             " sample could be read");
  }

  RolloutPlanner planner = start ? RolloutPlanner(config, start->planner) : RolloutPlanner(config);
  PlannerState state = planner.state();

  // Each record's parameters (from the Policy that ran) and its cost under this
  // configuration, per leg.
  std::array<std::vector<Sample>, kLegs> samples;
  const auto points = static_cast<std::size_t>(config.motion.recorder.points);
  std::uint32_t max_policy_id = 0, max_rollout_id = 0;
  for (const auto& [id, p] : policies) {
    max_policy_id = std::max(max_policy_id, id);
    max_rollout_id = std::max(max_rollout_id, p.rollout_id);
  }
  for (const RecordInput& in : records) {
    if (in.leg >= kLegs || in.cycle.points.size() != points) {
      ++sum.bad_cycles;
      continue;
    }
    const learning::PolicyLearner* learner = planner.leg_learner(in.leg);
    const auto p = policies.find(in.policy_id);
    if (p == policies.end() || (in.rollout_id != 0 && p->second.rollout_id != in.rollout_id)) {
      ++sum.unmatched;
      continue;
    }
    if (learner == nullptr) continue;  // nothing of this leg is learned
    motion::Policy ran = p->second;
    if (in.rollout_id == 0) {
      // The mean exo_trajectory ran after the rollout's one cycle (motion::PolicySwitch).
      motion::revert_to_mean(ran);
      ++sum.mean_cycles;
    }
    Sample s;
    if (!theta_of(ran, learner->config().layout, s.theta)) {
      ++sum.bad_cycles;
      continue;
    }
    s.cost = learner->cost().evaluate(in.cycle, s.theta).total_cost;
    if (!std::isfinite(s.cost)) {
      ++sum.bad_cycles;
      continue;
    }
    samples[in.leg].push_back(std::move(s));
  }

  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const learning::PolicyLearner* learner = planner.leg_learner(leg);
    OfflineLegSummary& ls = sum.legs[leg];
    const std::vector<Sample>& ss = samples[leg];
    ls.rollouts = ss.size();
    if (learner == nullptr || ss.empty() || !state.legs[leg]) continue;
    Eigen::VectorXd costs(static_cast<Eigen::Index>(ss.size()));
    std::vector<double> cost_list;
    for (std::size_t k = 0; k < ss.size(); ++k) {
      costs[static_cast<Eigen::Index>(k)] = ss[k].cost;
      cost_list.push_back(ss[k].cost);
    }
    ls.best_cost = costs.minCoeff();
    ls.worst_cost = costs.maxCoeff();
    ls.median_cost = median_of(cost_list);
    learning::LearnerState& sg = state.legs[leg]->shape_gain;
    Eigen::Index best = 0;
    (void)costs.minCoeff(&best);
    if (ls.best_cost < sg.best_cost) {
      sg.best_cost = ls.best_cost;
      sg.best_theta = ss[static_cast<std::size_t>(best)].theta;
    } else if (start && sg.best_cost < ls.best_cost) {
      // The checkpoint's learner has run a cheaper rollout than any of the recording (same
      // cost, this configuration): it learned past the recorded session, whose average would
      // take it back. Its mean stays.
      ls.kept_checkpoint_mean = true;
      continue;
    }
    if (ss.size() < 2) continue;  // one rollout carries no comparison
    // Eq. 21 over the total costs (one time step), h of this configuration: PI^BB's mean.
    const Eigen::VectorXd prob =
        learning::pi2_probabilities(costs, learner->config().shape_gain.options.updater.h);
    ls.effective_rollouts = learning::effective_sample_size(prob);
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(ss[0].theta.size());
    for (std::size_t k = 0; k < ss.size(); ++k)
      mean += prob[static_cast<Eigen::Index>(k)] * ss[k].theta;
    (void)learner->shape_gain().bounds().clip(mean);
    learning::Distribution& d = sg.search.distribution;
    ls.mean_shift = (mean - d.mean).norm();
    d.mean = mean;
    // The batch in progress was sampled around the old mean: it starts again around the new.
    sg.fresh.clear();
    sg.reused.clear();
    sg.mean_cost = std::numeric_limits<double>::quiet_NaN();
    ls.updated = true;
  }
  // Ids past every recorded one: records still in flight from the recorded session can never
  // be taken for this learner's rollouts.
  state.next_policy_id = std::max(state.next_policy_id, max_policy_id + 1);
  state.next_rollout_id = std::max(state.next_rollout_id, max_rollout_id + 1);

  // The state must give a planner whose mean passes the trajectory service's validator.
  RolloutPlanner trained(config, state);
  const motion::PolicyCheck check = trained.validator().check(trained.mean_policy());
  if (!check.ok()) {
    throw std::runtime_error(path +
                             ": the trained mean policy fails the trajectory service's "
                             "validator (a bug)");
  }
  result.checkpoint.planner = trained.state();

  // The intent data: every readable cycle, whoever's policy ran it.
  IntentData data(config.intent);
  result.checkpoint.window_dim = config.intent.features.size;
  if (start) {
    result.checkpoint.model_id = start->model_id;
    if (start->window_dim == config.intent.features.size) data.restore(start->window);
  }
  for (const RecordInput& in : records) {
    if (in.leg < kLegs && in.cycle.points.size() == points) data.add_cycle(in.cycle);
  }
  sum.intent_points = data.smallest();
  if (!config.intent.enabled) {
    sum.intent_error = "learner.intent.enabled is false";
  } else if (sum.intent_points < config.intent.min_points) {
    sum.intent_error = "fewer pairs than learner.intent.min_points (" +
                       std::to_string(sum.intent_points) + " < " +
                       std::to_string(config.intent.min_points) + ")";
  } else {
    const TrainedIntent t = train_intent(data.snapshot(), config.intent.training);
    sum.intent_trained = t.error.empty();
    sum.intent_error = t.error;
    sum.intent_rmse_rad = t.rmse_rad;
    sum.intent_seconds = t.seconds;
  }
  result.checkpoint.window = data.window();
  return result;
}

std::string summary_json(const OfflineSummary& s) {
  std::ostringstream o;
  auto str = [](const std::string& v) {
    std::string out = "\"";
    for (char c : v) {
      if (c == '"' || c == '\\') out += '\\';
      out += (static_cast<unsigned char>(c) < 0x20) ? ' ' : c;
    }
    return out + "\"";
  };
  o << "{\"recording\":" << str(s.recording) << ",\"records\":" << s.records
    << ",\"cycle_records\":" << s.cycle_records << ",\"policies\":" << s.policies
    << ",\"other\":" << s.other << ",\"undecodable\":" << s.undecodable
    << ",\"unmatched\":" << s.unmatched << ",\"mean_cycles\":" << s.mean_cycles
    << ",\"bad_cycles\":" << s.bad_cycles << ",\"legs\":[";
  for (std::size_t l = 0; l < kLegs; ++l) {
    const OfflineLegSummary& g = s.legs[l];
    o << (l ? "," : "") << "{\"leg\":" << l << ",\"rollouts\":" << g.rollouts
      << ",\"updated\":" << (g.updated ? "true" : "false")
      << ",\"kept_checkpoint_mean\":" << (g.kept_checkpoint_mean ? "true" : "false")
      << ",\"best_cost\":" << json_number(g.best_cost)
      << ",\"median_cost\":" << json_number(g.median_cost)
      << ",\"worst_cost\":" << json_number(g.worst_cost)
      << ",\"effective_rollouts\":" << json_number(g.effective_rollouts)
      << ",\"mean_shift\":" << json_number(g.mean_shift) << "}";
  }
  o << "],\"intent\":{\"points\":" << s.intent_points
    << ",\"trained\":" << (s.intent_trained ? "true" : "false")
    << ",\"error\":" << str(s.intent_error) << ",\"rmse_rad\":[";
  for (std::size_t j = 0; j < kJoints; ++j)
    o << (j ? "," : "") << json_number(s.intent_trained ? s.intent_rmse_rad[j] : std::nan(""));
  o << "],\"seconds\":" << json_number(s.intent_seconds) << "},\"damaged\":" << str(s.damaged)
    << "}";
  return o.str();
}

}  // namespace exo::learner
