# Your own tabular decision problem (docs/tabular.md): the MDP, a linear reward's features and
# optionally the true theta, in one .npz (gac.tabular.problem: keys, `save_tabular_problem`), with
# demonstrations from a file; e.g.
#   gac-train env=tabular_file env.path=model.npz env.demos=choices.csv algo=mle
name: tabular_file
family: tabular
workspace: gac.workspaces.tabular.TabularWorkspace
num_steps: 300            # IRL gradient steps
path: ???                 # the problem file (.npz)
demos: null               # demonstrations (.npz or .csv); null: sampled from the file's theta_true
num_demos: 100            # sampled demonstrations (only without env.demos)
demo_length: 60           # sampled, infinite horizon only: truncation length
fixed_params: []          # names (or indices) of parameters held at 0: a normalisation, e.g. one
                          # alternative's utility when the features can shift the reward by a constant
contrasts: null           # {name: {parameter: weight}}: reward differences with standard errors
counterfactual_delta: null  # theta' - theta for the Eq. 9 check (d numbers), or null
problem:
  _target_: gac.tabular.problem.load_tabular_problem
  path: ${..path}
log_every_steps: 10
checkpoint_every_steps: 50
