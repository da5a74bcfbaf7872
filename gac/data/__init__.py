"""Typed batches, the replay buffer and demonstration files."""
