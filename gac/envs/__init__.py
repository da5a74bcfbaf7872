"""Environments: DeepMind Control (`gac.envs.dmc`) and the families added beside it."""
