"""Example inputs shipped with gac, so the README's commands run on a fresh clone."""
