"""The committed run configurations (pipelines/configs): each one loads into the config its
command reads, every shard folder a training or promotion run reads is made by a committed
datagen config, and no validation shape is a training shape, so the shipped model's choice can
be remade from the repository alone and was made on pairs it had not trained on."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pipelines.datagen import DatagenConfig
from pipelines.demo import DemoConfig
from pipelines.evaluate import EvalConfig
from pipelines.train import TrainConfig
from rocnet.config import load_config

ROOT = Path(__file__).parents[2]
CONFIGS = ROOT / "pipelines" / "configs"
RUN_FOLDERS = ("scans", "pretrained")  # the shipped model's runs: datagen, train, promote


def config_class(path: Path) -> type:
    name = path.name
    if name.startswith("datagen"):
        return DatagenConfig
    if name.startswith("train"):
        return TrainConfig
    if name.startswith("promote"):
        return EvalConfig
    return DemoConfig


ALL = sorted(CONFIGS.rglob("*.yaml"))


@pytest.mark.parametrize("path", ALL, ids=[str(p.relative_to(CONFIGS)) for p in ALL])
def test_every_committed_config_loads_into_its_command_config(path):
    # An unknown key, a mistyped value or a bad protocol name raises here, naming the file.
    cfg = load_config(config_class(path), path)
    assert cfg == load_config(config_class(path), path)


def shard_folders(value: str | None) -> list[str]:
    return [s for s in (value or "").split(",") if s]


def datagen_by_out(folder: str) -> dict[str, DatagenConfig]:
    return {
        c.out: c
        for c in (load_config(DatagenConfig, p) for p in (CONFIGS / folder).glob("datagen*.yaml"))
    }


def source_key(cfg: DatagenConfig) -> tuple:
    """What identifies the shapes of a set: a generated source by its family and seed (shape i
    of seed s is seeded s * 1,000,003 + i), a dataset by its path and split."""
    s = cfg.source
    return ("generated", s.family, s.seed) if s.kind == "generated" else (s.kind, s.path, s.split)


def runs(folder: str) -> list[tuple[Path, list[str], list[str]]]:
    """(config, the shard folders it trains on, those it validates or chooses on)."""
    out = []
    for p in sorted((CONFIGS / folder).glob("train*.yaml")):
        t = load_config(TrainConfig, p)
        out.append((p, shard_folders(t.train_shards), shard_folders(t.val_shards)))
    for p in sorted((CONFIGS / folder).glob("promote*.yaml")):
        out.append((p, [], shard_folders(load_config(EvalConfig, p).data)))
    return out


@pytest.mark.parametrize("folder", RUN_FOLDERS)
def test_every_shard_folder_a_run_reads_is_made_by_a_committed_datagen_config(folder):
    made = datagen_by_out(folder)
    for path, train, val in runs(folder):
        missing = [s for s in train + val if s not in made]
        assert not missing, f"{path.name} reads {missing}, which no datagen config makes"


@pytest.mark.parametrize("folder", RUN_FOLDERS)
def test_no_validation_or_promotion_shape_is_a_training_shape(folder):
    made = datagen_by_out(folder)
    trained = {source_key(made[s]) for _, train, _ in runs(folder) for s in train}
    for path, _, val in runs(folder):
        shared = {source_key(made[s]) for s in val} & trained
        assert not shared, f"{path.name} validates on training shapes {shared}"


def test_the_held_out_screen_sets_are_in_no_training_validation_or_promotion_set():
    """benchmarks/screen.sh on runs/scans/shards/heldout: shapes no model trained or was chosen
    on, the protocol and parameters of the validation set each one twins."""
    made = datagen_by_out("scans")
    held = {out: c for out, c in made.items() if Path(out).name.startswith("heldout-")}
    assert len(held) == 4, sorted(held)
    used = {source_key(made[s]) for _, train, val in runs("scans") for s in train + val}
    others = {source_key(c) for out, c in made.items() if out not in held}
    for out, cfg in held.items():
        assert source_key(cfg) not in used | others, f"{out}: its shapes are in another set"
        twin = made[out.replace("heldout-", "val-")]
        assert (cfg.protocols, cfg.params, cfg.source.family) == (
            twin.protocols,
            twin.params,
            twin.source.family,
        ), f"{out} is not its validation set's twin"


@pytest.mark.parametrize("script", ["scan_suite.sh", "dense_views.sh"])
def test_the_scored_generated_shapes_are_in_no_training_set(script):
    text = (ROOT / "benchmarks" / script).read_text()
    drawn = {
        ((re.search(r"source\.family=(\w+)", c) or ["", "primitives"])[1], int(m[1]))
        for c in text.split("rocnet evaluate")[1:]
        if (m := re.search(r"source\.seed=(\d+)", c))
    }
    # dense_views.sh names its seed sets once (DENSE_SET): primitive, organic, organic cut views
    for m in re.finditer(r"prim=(\d+) organic=(\d+) cut=(\d+)", text):
        drawn |= {("primitives", int(m[1])), ("organic", int(m[2])), ("organic", int(m[3]))}
    assert {f for f, _ in drawn} == {"primitives", "organic"}, "both families, by seed"
    made = datagen_by_out("scans") | datagen_by_out("pretrained")
    trained = {source_key(made[s]) for f in RUN_FOLDERS for _, train, _ in runs(f) for s in train}
    assert not {("generated", f, s) for f, s in drawn} & trained


def test_a_config_with_an_unknown_key_is_refused_with_the_file_named(tmp_path):
    bad = tmp_path / "promote-typo.yaml"
    text = (CONFIGS / "scans" / "promote-large.yaml").read_text()
    bad.write_text(text.replace("promote: true", "promot: true"))
    with pytest.raises(ValueError, match="promot") as err:
        load_config(EvalConfig, bad)
    assert "promote-typo.yaml" in str(err.value)


def test_a_datagen_config_a_protocol_cannot_use_is_refused_before_ray_starts(tmp_path):
    """Partial crops of 768 points from 512-point clouds: refused on reading, the file named."""
    bad = tmp_path / "datagen-small.yaml"
    bad.write_text("protocols:\n  partial_noise: 1.0\nparams:\n  num_points: 512\n")
    with pytest.raises(ValueError, match="datagen-small.yaml: params.partial_points"):
        load_config(DatagenConfig, bad)
    bad.write_text("protocols:\n  partial_noise: 0\n  clean: 1\nparams:\n  num_points: 512\n")
    assert load_config(DatagenConfig, bad).params.num_points == 512  # weight 0: not used
