"""Video files (sim/video.py) decode to the frames written, in every format pfea offers; the
arm's recoloured meshes (sim/mesh_colours.py) keep their materials' colours."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from PIL import Image

from pfea_cli.config_sim import RecordSettings
from pfea_cli.sim import mesh_colours
from pfea_cli.sim.recorder import RecordError, check
from pfea_cli.sim.video import VideoError, VideoWriter


def _frames(n: int, w: int = 96, h: int = 64) -> list[np.ndarray]:
    """Frames whose left half brightens from one to the next (decodable, lossy or not)."""
    out = []
    for k in range(n):
        img = np.zeros((h, w, 3), np.uint8)
        img[:, : w // 2] = (20 * k, 100, 200)
        out.append(img)
    return out


def decode(path) -> list[np.ndarray]:
    """Every frame of a video file as RGB (OpenCV for mp4/webm/avi, Pillow for gif)."""
    if str(path).endswith(".gif"):
        with Image.open(path) as im:
            frames = []
            for k in range(im.n_frames):
                im.seek(k)
                frames.append(np.asarray(im.convert("RGB")))
            return frames
    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    cap.release()
    return frames


@pytest.mark.parametrize("ext", [".mp4", ".webm", ".avi", ".gif"])
def test_every_format_decodes_to_the_frames_written(tmp_path, ext):
    path = tmp_path / f"v{ext}"
    frames = _frames(7)
    writer = VideoWriter(path, 8.0, (96, 64))
    for f in frames:
        writer.write(f)
    writer.close()
    assert writer.frames == 7
    got = decode(path)
    assert len(got) == 7
    assert got[0].shape == (64, 96, 3)
    # the content survives compression: the left half brightens, the right stays black
    assert got[-1][:, :40, 0].mean() > got[0][:, :40, 0].mean() + 60
    assert got[3][:, 60:].mean() < 25


def test_wrong_size_and_unknown_formats_are_refused(tmp_path):
    writer = VideoWriter(tmp_path / "v.mp4", 8.0, (96, 64))
    with pytest.raises(ValueError, match="frame is 64x96"):
        writer.write(np.zeros((96, 64, 3), np.uint8))
    writer.close()
    with pytest.raises(VideoError, match="name a .mp4, .webm, .avi, .gif file"):
        VideoWriter(tmp_path / "v.mov", 8.0, (96, 64))


def test_recording_checks_name_the_fix(tmp_path):
    with pytest.raises(RecordError, match="create it first"):
        check(tmp_path / "missing" / "v.mp4", RecordSettings())
    with pytest.raises(RecordError, match="unknown \\[record\\] view 'top'"):
        check(tmp_path / "v.mp4", RecordSettings(view="top"))
    with pytest.raises(RecordError, match="name a .mp4"):
        check(tmp_path / "v.txt", RecordSettings())


def test_a_two_material_mesh_keeps_each_colour(tmp_path):
    """Two squares, one per material: the recoloured OBJ points each at its colour's patch."""
    (tmp_path / "m.mtl").write_text("newmtl Blue\nKd 0.1 0.2 0.9\nnewmtl Grey\nKd 0.5 0.5 0.5\n")
    (tmp_path / "m.obj").write_text(
        "mtllib m.mtl\n"
        "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\n"
        "v 0.3 0 0\nv 0.4 0 0\nv 0.4 0.1 0\nv 0.3 0.1 0\n"
        "vn 0 0 1\n"
        "usemtl Blue\nf 1//1 2//1 3//1 4//1\n"
        "usemtl Grey\nf 5//1 6//1 7//1 8//1\n"
    )
    out = mesh_colours.recolour(tmp_path / "m.obj", tmp_path / "out")
    assert out is not None
    text = out.read_text()
    faces = [line for line in text.splitlines() if line.startswith("f ")]
    assert len(faces) == 4  # each quad fanned into two triangles, none merged away
    uvs = [float(line.split()[1]) for line in text.splitlines() if line.startswith("vt ")]
    atlas = cv2.imread(str(out.with_suffix(".png")))[:, :, ::-1]
    for face, want in ((faces[0], (26, 51, 230)), (faces[-1], (128, 128, 128))):
        u = uvs[int(face.split()[1].split("/")[1]) - 1]
        assert tuple(atlas[0, int(u * atlas.shape[1])]) == pytest.approx(want, abs=1)
    assert mesh_colours.recolour(tmp_path / "m.obj", tmp_path / "out") == out  # cached
