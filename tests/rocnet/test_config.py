import pytest

from pipelines.demo import DemoConfig
from rocnet.config import ModelConfig, PoseConfig, config_hash, config_to_dict, load_config


def test_yaml_and_overrides(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("dim: 64\nlayers: 3\ndgcnn_channels: [32, 32]\n")
    cfg = load_config(ModelConfig, path, ["heads=8", "angle_tau=0.5"])
    assert (cfg.dim, cfg.layers, cfg.heads, cfg.angle_tau) == (64, 3, 8, 0.5)
    assert cfg.dgcnn_channels == (32, 32)
    assert load_config(ModelConfig, path) != ModelConfig()


def test_nested_sections_and_dotted_overrides(tmp_path):
    path = tmp_path / "demo.yaml"
    path.write_text("train:\n  steps: 10\n  model:\n    dim: 32\n")
    cfg = load_config(
        DemoConfig,
        path,
        ["train.model.layers=2", "evaluate.pose.icp=true", "evaluate.pose.refine=[0.5]"],
    )
    assert cfg.train.steps == 10 and cfg.train.model.dim == 32 and cfg.train.model.layers == 2
    assert cfg.evaluate.pose.icp and cfg.evaluate.pose.refine == (0.5,)


@pytest.mark.parametrize(
    "cls, text, message",
    [
        (ModelConfig, "dimm: 64\n", "unknown key"),
        (ModelConfig, "dim: sixty\n", "expected int"),
        (ModelConfig, "dim: 30\n", "multiple of heads"),
        (ModelConfig, "attention_mode: fast\n", "binned or exact"),
        (ModelConfig, "local_features: sift\n", "local_features: none or fpfh"),
        (ModelConfig, "fpfh_radii: [0.3, 0.15]\n", "0 < normals <= features"),
        (ModelConfig, "- 1\n- 2\n", "mapping"),
        (ModelConfig, "dim: [\n", "not valid YAML"),
        (PoseConfig, "icp_normal_radius: 0\n", "icp_normal_radius must be > 0"),
        (PoseConfig, "icp_threshold: -0.05\n", "icp_threshold must be > 0"),
        (PoseConfig, "icp_iters: 0\n", "icp_iters must be >= 1"),
        (PoseConfig, "passes: 0\n", "passes must be >= 1"),
    ],
)
def test_bad_configs_are_refused_with_the_reason(tmp_path, cls, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as err:
        load_config(cls, path)
    assert str(path) in str(err.value)  # the file is named, once
    assert str(err.value).count(str(path)) == 1


def test_bad_override_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="key=value"):
        load_config(PoseConfig, None, ["icp"])
    with pytest.raises(ValueError, match="not found"):
        load_config(PoseConfig, tmp_path / "nope.yaml")


def test_hash_is_stable_and_sensitive():
    assert config_hash(ModelConfig()) == config_hash(ModelConfig())
    assert config_hash(ModelConfig()) != config_hash(ModelConfig(dim=64))
    assert config_to_dict(ModelConfig())["dgcnn_channels"] == [64, 64, 128, 256]
