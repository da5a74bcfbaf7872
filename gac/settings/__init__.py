"""The settings a user types: where the Hydra configs live, their resolvers, the typed schemas,
their validation and gac-train's pre-flight check."""
