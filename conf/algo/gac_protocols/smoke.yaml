# GAC's part of experiment=smoke, merged into algo.dmc.
initial_batch_size: 64      # learner x0~ per reward step at a smoke run's size
