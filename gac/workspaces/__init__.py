"""One Workspace per environment family."""
