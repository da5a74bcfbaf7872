"""A run directory's life: its file names (run_dir), its lock, atomic checkpoints, the
divergence guard, preemption, provenance, the metrics logger, and the labels of a run's
variants; read by the Workspace, the commands and the report."""
