"""Where gac's Hydra configs live (`gac/conf`, a link to the repo's `conf/`): the one constant
the commands, the pre-flight check and the validation of algorithm/family pairs share."""

from pathlib import Path

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")
