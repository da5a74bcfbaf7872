# What the rl presets (cpu, paper) share: SAC's constants, the RL loop's cadences and GAC's
# options that are not budget-bound. A preset composes this and sets only its own values
# (network widths, batch, rates, seed steps, GAC's rates and schedule).
# Types and ranges: gac.settings.schema.RLSchema.
hidden_depth: 2
learn_temperature: true       # false: SAC's alpha stays at init_temperature (a fixed temperature)
tau: 0.005
target_update_every_steps: 2
actor_update_every_steps: 1
replay_capacity: 1000000
discount: 0.99
log_std_bounds: [-5.0, 2.0]
# The RL loop (gac.workspaces.dmc.DMCWorkspace), in agent steps.
eval_every_steps: 10000       # deterministic-policy evaluation -> eval/episode_reward
num_eval_episodes: 10
num_final_eval_episodes: 20  # the final evaluation (the reported return): the paper's 20 trajectories
log_every_steps: 1000         # train/* losses and steps/s
checkpoint_every_steps: 10000 # checkpoints/latest.pt at the next episode end
save_replay: true             # store the replay buffer inside latest.pt (exact resume)
reward_snapshot_every_steps: null  # k: an imitation run also saves its reward every k steps as rewards/reward_<step>.pt (gac-transfer reward=<step>)
q_gradient_check_rollouts: 0  # algo=gac: k > 0 checks the Eq. 7 direction against Monte Carlo on k sampled episodes at each eval
