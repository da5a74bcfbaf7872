# GAC's part of experiment=table2_cpu, merged into algo.dmc when both are chosen (the sweep's
# other algorithms never read it): the reward's schedule per task, protocol.gac_schedule.
reward_update_until: ${oc.select:protocol.gac_schedule.${env.name}.until,0.7}  # frozen at this fraction of the budget
reward_lr_decay: ${oc.select:protocol.gac_schedule.${env.name}.decay,constant}
