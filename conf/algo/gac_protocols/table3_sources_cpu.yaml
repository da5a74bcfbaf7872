# GAC's part of experiment=table3_sources_cpu, merged into algo.dmc when both are chosen.
reward_update_until: 0.7    # the reward transferred is r_theta frozen at 70% of the budget
