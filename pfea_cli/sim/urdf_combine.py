"""Build one URDF of the UR5e with the Robotiq 2F-85 on its flange, from `airo-models` files.

One multibody (not two bodies glued by a constraint) keeps IK, joint control and collision
filtering in one place. The airo-models files use `drake:` attributes without declaring the
namespace, so they are edited as text: drake extensions dropped, mesh paths made absolute, gripper
links/joints prefixed with `gripper_` (both files have a `base_link`).
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from pathlib import Path

from pfea_cli.sim.mesh_colours import VERSION, coloured_visuals

TCP_OFFSET_M = 0.155
"""Distance along the tool axis from the gripper's base to the point between the finger pads."""


def _body(text: str) -> str:
    inner = re.search(r"<robot[^>]*>(.*)</robot>", text, re.S)
    if inner is None:
        raise ValueError("not a URDF: no <robot> element")
    body = inner.group(1)
    body = re.sub(r"<drake:[^>]*/>", "", body)
    body = re.sub(r"<drake:(\w+)[^>]*>.*?</drake:\1>", "", body, flags=re.S)
    body = re.sub(r'\s+drake:[\w-]+="[^"]*"', "", body)
    body = re.sub(r"<transmission.*?</transmission>", "", body, flags=re.S)
    return body


_TINY_INERTIAL = (
    '<inertial><mass value="0.001"/><origin xyz="0 0 0"/>'
    '<inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>'
)


def _add_inertials(body: str) -> str:
    """Links without <inertial> get mass 1 kg in PyBullet (a 1 kg finger pad!); give them 1 g."""
    body = re.sub(
        r'<link name="([^"]+)"\s*/>',
        lambda m: f'<link name="{m.group(1)}">{_TINY_INERTIAL}</link>',
        body,
    )

    def fix(m: re.Match[str]) -> str:
        block = m.group(0)
        return block if "<inertial" in block else block.replace(">", ">" + _TINY_INERTIAL, 1)

    return re.sub(r'<link name="[^"]+"\s*>.*?</link>', fix, body, flags=re.S)


def _absolute_meshes(body: str, base_dir: Path) -> str:
    def fix(m: re.Match[str]) -> str:
        return f'filename="{(base_dir / m.group(1)).resolve()}"'

    return re.sub(r'filename="([^"]+)"', fix, body)


def _prefix(body: str, prefix: str) -> str:
    body = re.sub(r'<link name="([^"]+)"', lambda m: f'<link name="{prefix}{m.group(1)}"', body)
    body = re.sub(r'<joint name="([^"]+)"', lambda m: f'<joint name="{prefix}{m.group(1)}"', body)
    body = re.sub(
        r'(parent|child) link="([^"]+)"',
        lambda m: f'{m.group(1)} link="{prefix}{m.group(2)}"',
        body,
    )
    body = re.sub(r'mimic joint="([^"]+)"', lambda m: f'mimic joint="{prefix}{m.group(1)}"', body)
    return body


def combined_urdf(coloured: bool = False) -> Path:
    """Write (once per content) and return the path of the combined UR5e + 2F-85 URDF;
    `coloured`: with one visual per mesh material (sim/mesh_colours.py), for the viewers."""
    from airo_models import get_urdf_path

    arm_path = Path(get_urdf_path("ur5e"))
    grip_path = Path(get_urdf_path("robotiq_2f_85"))
    arm = _absolute_meshes(_body(arm_path.read_text()), arm_path.parent)
    grip = _absolute_meshes(_body(grip_path.read_text()), grip_path.parent)
    grip = _prefix(grip, "gripper_")
    mount = f"""
  <joint name="tool0_to_gripper" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="tool0"/>
    <child link="gripper_base_link"/>
  </joint>
  <link name="tcp">{_TINY_INERTIAL}</link>
  <joint name="gripper_to_tcp" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 {TCP_OFFSET_M}"/>
    <parent link="gripper_base_link"/>
    <child link="tcp"/>
  </joint>
"""
    arm, grip = _add_inertials(arm), _add_inertials(grip)
    text = f'<?xml version="1.0" ?>\n<robot name="ur5e_robotiq_2f_85">\n{arm}\n{grip}\n{mount}</robot>\n'  # noqa: E501
    out_dir = Path(os.environ.get("PFEA_CACHE", Path(tempfile.gettempdir()) / "pfea-cache"))
    out_dir.mkdir(parents=True, exist_ok=True)
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    out = out_dir / f"ur5e_robotiq_2f_85_{digest}{f'_coloured_{VERSION}' if coloured else ''}.urdf"
    if not out.exists():
        if coloured:
            text = coloured_visuals(text, out_dir / "meshes")
        tmp = out.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(out)
    return out
