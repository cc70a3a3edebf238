// The one loader of rmarl.v1.ExperimentConfig: protobuf text format over the built-in
// defaults and the chosen algorithm preset, then flag overrides, then range checks. Every
// error is InvalidArgument naming the field (and the line for parse errors). Pure functions;
// thread-safe.
#ifndef RMARL_CONFIG_CONFIG_H_
#define RMARL_CONFIG_CONFIG_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "envs/env.h"
#include "rmarl/v1/config.pb.h"
#include "rmarl/v1/transition.pb.h"

namespace rmarl {

// The hyperparameters of a named preset: "openai-tf" (the default) or "robust-marl-pytorch".
// InvalidArgument naming algorithm.preset if unknown.
absl::StatusOr<v1::AlgorithmConfig> AlgorithmPreset(const std::string& name);

// Every field at its default: simple_spread, R-MADDPG for both teams, lambda = 1, the
// openai-tf preset, the reference replay schedule, loopback addresses.
v1::ExperimentConfig DefaultExperimentConfig();

// Parses `text` (source_name is used in messages) over the defaults and the preset it names,
// then applies `overrides`, each "field.path=value" (e.g. "replay.capacity=5000",
// "env.scenario=simple_tag", "algorithm.agents=MADDPG"), then validates.
absl::StatusOr<v1::ExperimentConfig> ParseExperimentConfig(
    const std::string& text, const std::vector<std::string>& overrides = {},
    const std::string& source_name = "config");

// Reads the file at `path` (NotFound if unreadable) and parses it as above.
absl::StatusOr<v1::ExperimentConfig> LoadExperimentConfig(
    const std::string& path, const std::vector<std::string>& overrides = {});

// What a binary's --config and --set flags mean: the file (empty path: the built-in
// defaults) with the overrides applied, validated.
absl::StatusOr<v1::ExperimentConfig> LoadExperimentConfigOrDefaults(
    const std::string& path, const std::vector<std::string>& overrides);

// What every long-running binary does first: the log level (its --log_level flag), then
// --config with the --set overrides. InvalidArgument naming the flag or the field.
absl::StatusOr<v1::ExperimentConfig> InitLoggingAndLoadConfig(
    const std::string& log_level, const std::string& config_path,
    const std::vector<std::string>& overrides);

// Applies one "field.path=value" override. InvalidArgument naming the path on an unknown
// field, a message or repeated field, or a value of the wrong type.
absl::Status ApplyOverride(const std::string& assignment, v1::ExperimentConfig* config);

// Range checks; InvalidArgument naming the first bad field and its value.
absl::Status ValidateExperimentConfig(const v1::ExperimentConfig& config);

// The replay rate limiter a config means. samples_per_insert 0 is the reference schedule:
// (round batches * algorithm.batch_size) / algorithm.update_every_env_steps, since each update
// round draws RoundBatches batches (30.72 for simple_spread at one critic step); error_buffer
// 0 is max(samples_per_insert * max_chunk_transitions + one round's rows, 25 rounds). Both the
// replay server and the learner use this.
v1::RateLimiterConfig EffectiveRateLimiter(const v1::ExperimentConfig& config);

// Agents of the config's scenario (1 if the scenario is unknown).
int NumAgents(const v1::ExperimentConfig& config);

// The remedies' options whose proto fields are optional: the set value, else the default
// (critic steps 1, policy delay 1, smoothing clip 0.5), so that a run directory written before
// the fields existed means what it meant.
int CriticStepsPerUpdate(const v1::AlgorithmConfig& algorithm);
int PolicyDelay(const v1::AlgorithmConfig& algorithm);
double TargetSmoothingClip(const v1::AlgorithmConfig& algorithm);

// Batches of one update round: one per agent and critic step (agent i's k-th critic batch is
// number k * agents + i).
int RoundBatches(const v1::ExperimentConfig& config);

// The engine options a config means (episode limit, action space, reward uncertainty and its
// placement).
// track_metrics is left at its default.
envs::EnvOptions EnvOptionsFor(const v1::ExperimentConfig& config);

// The schema of a scenario's transitions (each agent's obs_dim, action_dim and action space).
v1::Schema SchemaOf(const envs::ScenarioInfo& info, v1::ActionSpace action_space = v1::DISCRETE);

// The schema of the config's game (InvalidArgument naming env.scenario if unknown): a built-in
// scenario's, or an external game's from env.external (each agent's own action space).
absl::StatusOr<v1::Schema> SchemaFor(const v1::ExperimentConfig& config);

// What the service needs of the config's game: a built-in scenario's info, or for an external
// game (env.external) one built from it (one action part per agent, no episode metrics).
absl::StatusOr<envs::ScenarioInfo> GameInfoFor(const v1::EnvConfig& env);
bool IsExternalGame(const v1::ExperimentConfig& config);

// Whether an agent (of the adversaries' team or not) stores its true reward rather than the
// noisy one: algorithm.oracle_true_reward, for the teams algorithm.oracle_team names.
bool StoresTrueReward(const v1::AlgorithmConfig& algorithm, bool adversary);

// Half-width of the nature's uncertainty set: algorithm.nature_rho if set, else kappa * lambda.
double NatureRho(const v1::ExperimentConfig& config);

// The training binaries' (rmarl-train, rmarl-learner) machine-dependent default:
// learner.parallel_agents, where the config leaves it unset, is set on when `cores` >= 2 and
// off otherwise. Returns a line for the log that says what the run uses and why.
std::string ApplyMachineDefaults(int cores, v1::ExperimentConfig* config);

// Text format of a config (for status pages, logs and run directories). Proto3 leaves out
// fields equal to zero, so the text is complete only when read without defaults: use
// ParseCompleteExperimentConfig (reading it with ParseExperimentConfig would turn e.g. a
// lambda of 0 back into the default 1).
std::string ConfigToText(const v1::ExperimentConfig& config);

// Parses (and validates) text written by ConfigToText: absent fields are zero, not defaults.
absl::StatusOr<v1::ExperimentConfig> ParseCompleteExperimentConfig(
    const std::string& text, const std::string& source = "config");
// The same from a file (a run directory's config.textproto). NotFound if unreadable.
absl::StatusOr<v1::ExperimentConfig> LoadCompleteExperimentConfig(const std::string& path);

}  // namespace rmarl

#endif  // RMARL_CONFIG_CONFIG_H_
