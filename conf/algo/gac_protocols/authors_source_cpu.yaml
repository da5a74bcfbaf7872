# GAC's part of experiment=authors_source_cpu, merged into algo.dmc.
reward_update_until: 980000 # the reward learned to 980k of 1M (the step of the authors' saved rewards)
