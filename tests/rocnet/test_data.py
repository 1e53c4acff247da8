"""The training reader's augmentations: target turns (TrainConfig.turn_deg) and later-pass pairs
(TrainConfig.later_pass_share). The matches stay true, the pose follows, and the draws repeat for
a seed. And the whole object that synthetic pairs carry."""

import itertools

import numpy as np
import pytest

from datagen.pairs import ProtocolParams, make_pair
from datagen.shards import pair_sample, write_shard
from datagen.sources import load_generated
from rocnet.config import ModelConfig
from rocnet.data import reader
from rocnet.geometry import apply_transform, kabsch, rotation_angle_deg


@pytest.fixture(scope="module")
def shard(tmp_path_factory):
    folder = tmp_path_factory.mktemp("shards")
    shape = load_generated(1, seed=4)[0][0]
    params = ProtocolParams(num_points=256, partial_points=192)
    samples = [
        pair_sample(
            make_pair(shape.points, "partial_noise", np.random.default_rng(i), params),
            shape,
            ModelConfig(),
            f"pair{i:03d}",
            i,
        )
        for i in range(6)
    ]
    write_shard(str(folder), "shard-000000.tar", samples)
    return [str(folder / "shard-000000.tar")]


def read(urls, n=6, **kw):
    return list(itertools.islice(reader(urls, normalize=True, **kw), n))


def match_residual(batch) -> np.ndarray:
    n, m = batch["src"].shape[1], batch["tgt"].shape[1]
    rows, cols = np.nonzero(batch["gt"][0, :n, :m].numpy() > 0.5)
    moved = apply_transform(batch["src"][0].numpy()[rows], batch["pose"][0].numpy())
    return np.linalg.norm(moved - batch["tgt"][0].numpy()[cols], axis=1)


def test_turned_targets_keep_their_matches_and_normals_under_the_new_pose(shard):
    plain, turned = read(shard), read(shard, turn_deg=90, seed=3)
    extra = []
    for a, b in zip(plain, turned, strict=True):
        np.testing.assert_array_equal(a["src"], b["src"])
        np.testing.assert_allclose(match_residual(a), match_residual(b), atol=1e-5)
        turn = b["pose"][0].numpy()[:3, :3] @ a["pose"][0].numpy()[:3, :3].T
        extra.append(rotation_angle_deg(turn))
        # the normals turned with the points, and still fit them
        np.testing.assert_allclose(
            b["tgt_normals"][0].numpy(), a["tgt_normals"][0].numpy() @ turn.T, atol=1e-5
        )
        np.testing.assert_allclose(b["tgt"][0].numpy().mean(0), 0, atol=1e-5)
    assert 1 < min(extra) and max(extra) <= 90 + 1e-4


def test_the_turns_repeat_for_a_seed_and_differ_between_seeds(shard):
    first, again, other = (read(shard, turn_deg=60, seed=s) for s in (5, 5, 6))
    for a, b, c in zip(first, again, other, strict=True):
        np.testing.assert_array_equal(a["tgt"], b["tgt"])
        assert not np.allclose(a["tgt"], c["tgt"])


def test_a_turn_out_of_range_is_refused_when_the_reader_is_built(shard):
    with pytest.raises(ValueError, match="turn_deg must be in"):
        reader(shard, turn_deg=-10)


def test_later_pass_pairs_are_near_aligned_and_keep_their_matches(shard):
    """TrainConfig.later_pass_share: a pair posed as a later network pass sees it, the source
    moved near the target, its pose a small error, every true match still true."""
    from scipy.spatial import cKDTree

    plain, posed = read(shard), read(shard, turn_deg=90, seed=3, later_pass=(1.0, 20.0, 0.1))
    for a, b in zip(plain, posed, strict=True):
        np.testing.assert_allclose(match_residual(a), match_residual(b), atol=1e-5)
        pose = b["pose"][0].numpy()
        assert rotation_angle_deg(pose[:3, :3]) <= 20 + 1e-4
        # the error turns about the target's centroid (0 when normalised) and shifts by <= 0.1
        assert np.linalg.norm(pose[:3, 3]) <= 0.1 + 1e-5
        # the source lies on the target where they overlap, as after a good first pass
        src, tgt = b["src"][0].numpy(), b["tgt"][0].numpy()
        assert np.median(cKDTree(tgt).query(src)[0]) < 0.2
        moved = apply_transform(b["shape"][0], pose)  # the object moved with the source
        assert cKDTree(moved).query(tgt)[0].max() < 0.08
        moved_by = kabsch(a["src"][0].numpy(), src)  # the source moved rigidly, its normals too
        np.testing.assert_allclose(apply_transform(a["src"][0].numpy(), moved_by), src, atol=1e-4)
        turn = moved_by[:3, :3]
        normals = b["src_normals"][0].numpy()
        np.testing.assert_allclose(normals, a["src_normals"][0].numpy() @ turn.T, atol=1e-4)


def test_a_share_of_later_pass_pairs_and_bad_settings(shard):
    def near(**kw):  # pairs rotated by at most 20 degrees, of 120
        batches = read(shard * 20, n=120, turn_deg=90, seed=1, **kw)
        return sum(rotation_angle_deg(b["pose"][0].numpy()[:3, :3]) <= 20 for b in batches)

    assert near() < 12 and 40 <= near(later_pass=(0.5, 20.0, 0.1)) <= 80
    for bad, message in (
        ((0.0, 20.0, 0.1), "later_pass_share"),
        ((0.5, 0.0, 0.1), "later_pass_deg"),
        ((0.5, 20.0, -1.0), "later_pass_offset"),
    ):
        with pytest.raises(ValueError, match=message):
            reader(shard, later_pass=bad)


def test_synthetic_pairs_carry_the_whole_object_in_the_source_frame(shard):
    from scipy.spatial import cKDTree

    for batch in read(shard):  # normalised: the object moved with the source
        shape = batch["shape"][0]
        assert shape.shape == (2048, 3)
        src, tgt = batch["src"][0].numpy(), batch["tgt"][0].numpy()
        # src is a noisy crop of the object: every point lies on it (noise clipped at 0.05) ...
        assert cKDTree(shape).query(src)[0].max() < 0.08
        # ... and the object under the true pose is where the target lies
        moved = apply_transform(shape, batch["pose"][0].numpy())
        assert cKDTree(moved).query(tgt)[0].max() < 0.08


def test_real_scan_pairs_carry_no_object():
    from datagen.pairs import Pair
    from rocnet.data import SHAPE_KEY

    shape = load_generated(1, seed=4)[0][0]
    pair = make_pair(shape.points, "clean", np.random.default_rng(0), ProtocolParams(256))
    real = Pair(pair.src, pair.tgt, pair.transform, pair.corr, "real")
    assert SHAPE_KEY in pair_sample(pair, shape, ModelConfig(), "a", 0)
    assert SHAPE_KEY not in pair_sample(real, shape, ModelConfig(), "b", 0)


def test_shards_named_every_way_a_user_writes_them(shard, tmp_path):
    import shutil

    from rocnet.data import shard_urls

    folder = tmp_path / "set"
    folder.mkdir()
    for i in range(2):
        shutil.copy(shard[0], folder / f"shard-{i:06d}.tar")
    one = str(folder / "shard-000000.tar")
    listed = tmp_path / "urls.txt"
    listed.write_text(f"{one}\n\n{folder / 'shard-000001.tar'}\n")
    braces = str(folder / "shard-{000000..000001}.tar")
    assert shard_urls(one) == ([one], None)
    assert shard_urls(braces)[0] == sorted(str(p) for p in folder.glob("*.tar"))
    assert shard_urls(f"{one},{braces}")[0][1:] == shard_urls(braces)[0]
    assert shard_urls(str(listed))[0] == shard_urls(str(folder))[0]
    assert shard_urls(f"pipe:cat {one}") == ([f"pipe:cat {one}"], None)
    # A single shard and its pipe: URL read the same pairs.
    ids = [[b["meta"][0]["seed"] for b in read(shard_urls(s)[0])] for s in (one, f"pipe:cat {one}")]
    assert ids[0] == ids[1] and len(ids[0]) == 6


def test_shards_that_are_not_there_or_not_shards_are_named(tmp_path):
    from rocnet.data import shard_urls

    (tmp_path / "shard-000000.tar").write_bytes(b"")
    with pytest.raises(ValueError, match=r"1 of 2 shards do not exist, such as .*000001\.tar"):
        shard_urls(str(tmp_path / "shard-{000000..000001}.tar"))
    junk = tmp_path / "weights.bin"
    junk.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(ValueError, match=r"weights\.bin.*neither a shard"):
        shard_urls(str(junk))
    with pytest.raises(ValueError, match=r"nowhere.*no such folder, shard or URL list"):
        shard_urls(str(tmp_path / "nowhere"))


def test_pairs_seen_in_turned_frames_keep_their_matches_relative_pose_and_object(shard):
    """TrainConfig.frame_deg: both clouds (points, normals, the whole object) turned by one
    rotation about the normalised frame's origin; every true match still true, the relative
    rotation's angle kept, the same turns for a seed."""
    plain, turned = read(shard), read(shard, frame_deg=180, seed=3)
    again = read(shard, frame_deg=180, seed=3)
    angles = []
    for a, b, c in zip(plain, turned, again, strict=True):
        np.testing.assert_array_equal(b["src"], c["src"])
        np.testing.assert_allclose(match_residual(a), match_residual(b), atol=1e-5)
        pa, pb = a["pose"][0].numpy(), b["pose"][0].numpy()
        assert rotation_angle_deg(pb[:3, :3]) == pytest.approx(rotation_angle_deg(pa[:3, :3]))
        frame = kabsch(a["src"][0].numpy(), b["src"][0].numpy())  # one rotation, no shift
        np.testing.assert_allclose(frame[:3, 3], 0, atol=1e-5)
        for k in ("src", "tgt"):
            np.testing.assert_allclose(apply_transform(a[k][0].numpy(), frame), b[k][0], atol=1e-4)
            normals = a[f"{k}_normals"][0].numpy() @ frame[:3, :3].T
            np.testing.assert_allclose(normals, b[f"{k}_normals"][0], atol=1e-4)
        np.testing.assert_allclose(apply_transform(a["shape"][0], frame), b["shape"][0], atol=1e-4)
        angles.append(rotation_angle_deg(frame[:3, :3]))
    assert min(angles) > 1 and max(angles) <= 180 + 1e-4
    with pytest.raises(ValueError, match="frame_deg must be in"):
        reader(shard, frame_deg=200)
