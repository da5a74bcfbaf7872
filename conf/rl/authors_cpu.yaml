# The authors' GAC rates (ermongroup/gac config/agent/gac.yaml) at CPU widths: their SAC, g and
# reward step sizes, target mixing, seed steps and warm-up, with rl=cpu's network widths and
# batch (a 1024-wide g_psi on 1024-row batches is ~10x a CPU step). For long sources (~1M agent
# steps) at which these small rates have room to act: experiment=authors_source_cpu.
# Beside it: rl=cpu (rates raised to act within ~1e5 steps) and rl=paper (the authors' widths too).
defaults:
  - base/common@_here_
  - _self_
name: authors_cpu
hidden_dim: 256
batch_size: 256
lr: 1.0e-4                    # the authors' actor, critic and temperature step size
init_temperature: 0.01        # the authors'
seed_steps: 5000              # the authors' uniform-random steps before the first update
