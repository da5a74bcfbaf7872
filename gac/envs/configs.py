"""An env config as a run sees it, without Hydra: `conf/env/<name>.yaml` merged with the env
configs its defaults list names (`base/dmc@_here_`, `kw`, ...), for code that reads an env's
settings outside a composed run (gac-transfer's target check, pixel demonstrations)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from gac.errors import UserError

HERE = "@_here_"


def env_config_path(conf_dir: str | Path, name: str) -> Path:
    """`<conf_dir>/env/<name>.yaml`; UserError naming the options when there is none."""
    path = Path(conf_dir) / "env" / f"{name}.yaml"
    if not path.is_file():
        options = sorted(p.stem for p in path.parent.glob("*.yaml"))
        raise UserError(f"unknown env {name!r}; options: {', '.join(options)}")
    return path


def _merged(path: Path) -> DictConfig:
    """The YAML at `path` composed with the configs of its own group that its defaults name
    (`<name>` or `<name>@_here_`, relative to its folder, recursively), in the defaults' order
    with `_self_` where it stands (else last); entries that choose other groups' options
    (`override /<group>: ...`, or another package) are not this config's keys and are
    skipped."""
    own = OmegaConf.load(path)
    body = OmegaConf.create({k: v for k, v in own.items() if k != "defaults"})
    entries = [e for e in own.get("defaults", []) if isinstance(e, str)]
    if "_self_" not in entries:
        entries.append("_self_")
    merged = OmegaConf.create()
    for entry in entries:
        if entry == "_self_":
            merged = OmegaConf.merge(merged, body)
            continue
        name = entry[: -len(HERE)] if entry.endswith(HERE) else entry
        if "@" not in name:
            merged = OmegaConf.merge(merged, _merged(path.parent / f"{name}.yaml"))
    return merged


def load_env_config(conf_dir: str | Path, name: str) -> DictConfig:
    """The env config `name` with its bases merged in (their keys first, the file's own over
    them), unresolved; UserError for an unknown name."""
    return _merged(env_config_path(conf_dir, name))
