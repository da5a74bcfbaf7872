"""The console commands: the thin gac-* entry points (cli), how gac-transfer builds its run
(transfer_run) and the reward probe (`python -m gac.commands.reward_probe`)."""
