"""gac: Bellman score estimation."""
