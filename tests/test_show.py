"""``srbp show``: key-pose strips and animations of real SBU and synthetic sequences."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from srbp.cli import main
from srbp.datasets.registry import DatasetSpec
from srbp.ingest import ingest_group
from srbp.sequence_drawing import GIF_PX, STRIP_POSE_PX, key_frames, load_sequence, mesh_edges


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A results folder with one synthetic group's frames."""
    root = tmp_path_factory.mktemp("results")
    ingest_group(DatasetSpec.from_dict("synthetic", {"n_sets": 2}), "p01p02",
                 root / "frames" / "synthetic" / "p01p02.parquet")
    return root


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def test_key_frames_are_evenly_spaced_with_both_ends() -> None:
    assert key_frames(31, 4) == [0, 10, 20, 30]
    assert key_frames(2, 6) == [0, 1]
    assert key_frames(0, 6) == []


def test_strips_of_two_synthetic_sequences(results: Path, tmp_path: Path) -> None:
    outs = []
    for sid in ("synthetic/p01p02/06/001", "synthetic/p01p02/08/001"):
        out = tmp_path / f"{sid.replace('/', '_')}.png"
        assert main(["show", sid, "--results", str(results), "--out", str(out),
                     "--poses", "3"]) == 0
        with Image.open(out) as im:
            assert im.size == (3 * STRIP_POSE_PX[0], STRIP_POSE_PX[1])
        outs.append(pixels(out))
    assert not np.array_equal(*outs)  # hugging and punching look different
    assert outs[0].std() > 10  # not a blank canvas


def test_animation_has_one_frame_per_drawn_frame(results: Path, tmp_path: Path) -> None:
    sid = "synthetic/p01p02/01/001"
    cap = load_sequence(sid, results / "frames" / "synthetic" / "p01p02.parquet")
    out = tmp_path / "a.gif"
    assert main(["show", sid, "--results", str(results), "--out", str(out), "--every", "4"]) == 0
    with Image.open(out) as im:
        assert im.size == GIF_PX
        assert im.n_frames == len(range(0, len(cap.positions), 4))


def test_real_sbu_sequence_with_mesh(sbu_root: Path, tmp_path: Path) -> None:
    frames = tmp_path / "frames" / "sbu" / "s01s02.parquet"
    ingest_group(DatasetSpec.from_dict("sbu", {"root": str(sbu_root)}), "s01s02", frames)
    sid = "sbu/s01s02/06/001"  # hugging: many mesh edges between the two people
    cap = load_sequence(sid, frames)
    from srbp.topology import load

    edges = mesh_edges(cap.positions[len(cap.positions) // 2], load("kinect15"))
    assert edges.shape[1:] == (2, 3) and len(edges) > 20
    plain, meshed = tmp_path / "plain.png", tmp_path / "mesh.png"
    assert main(["show", sid, "--results", str(tmp_path), "--out", str(plain),
                 "--poses", "2"]) == 0
    assert main(["show", sid, "--frames", str(frames), "--out", str(meshed), "--poses", "2",
                 "--mesh"]) == 0
    a, b = pixels(plain), pixels(meshed)
    assert a.shape == b.shape == (STRIP_POSE_PX[1], 2 * STRIP_POSE_PX[0], 3)
    assert not np.array_equal(a, b)


def test_unknown_sequence_is_one_clear_line(results: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "x.png"
    assert main(["show", "synthetic/p01p02/09/001", "--results", str(results),
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("srbp show: error: ") and "no sequence synthetic/p01p02/09/001" in err
    assert main(["show", "synthetic/p09p01/01/001", "--results", str(results)]) == 2
    assert "no such frames file" in capsys.readouterr().err
    assert not out.exists()


def test_the_automatic_view_puts_partners_side_by_side(sbu_root: Path, tmp_path: Path) -> None:
    """``--view auto`` looks perpendicular to the line joining the people's mean roots (from
    the coordinate origin's side): on the drawn axes the camera direction is orthogonal to
    that line; named views and AZ,EL are taken as given; a bad view is one line."""
    from srbp.errors import ConfigError
    from srbp.sequence_drawing import VIEWS, partner_direction, view_angles
    from srbp.topology import load

    frames = tmp_path / "frames" / "sbu" / "s01s02.parquet"
    ingest_group(DatasetSpec.from_dict("sbu", {"root": str(sbu_root)}), "s01s02", frames)
    cap = load_sequence("sbu/s01s02/06/001", frames)
    topo = load("kinect15")
    u = partner_direction(cap.positions, topo)
    az, el = view_angles("auto", cap.positions, topo)
    look = np.array([np.cos(np.radians(az)), np.sin(np.radians(az))])
    assert abs(float(look @ u)) < 1e-9 and el == VIEWS["front"][1]
    # the Kinect stands at the origin, in front of the people (depth > 0): the camera too
    assert look[1] < 0
    assert view_angles("side", cap.positions, topo) == VIEWS["side"]
    assert view_angles("-60,20", cap.positions, topo) == (-60.0, 20.0)
    one = cap.positions[:, :1]
    assert partner_direction(one, topo) is None
    assert view_angles("auto", one, topo) == VIEWS["front"]
    for bad in ("left", "10", "0,95"):
        with pytest.raises(ConfigError, match="--view"):
            view_angles(bad, cap.positions, topo)
    out = tmp_path / "top.png"
    assert main(["show", "sbu/s01s02/06/001", "--frames", str(frames), "--out", str(out),
                 "--poses", "2", "--view", "top"]) == 0
    assert not np.array_equal(pixels(out), pixels(_drawn(frames, tmp_path, "auto")))


def _drawn(frames: Path, tmp_path: Path, view: str) -> Path:
    out = tmp_path / f"{view}.png"
    assert main(["show", "sbu/s01s02/06/001", "--frames", str(frames), "--out", str(out),
                 "--poses", "2", "--view", view]) == 0
    return out
