"""The JAKA emulator backed by the PyBullet world: `pfea jaka-emulator --scene N`.

moveL / joint_move drive the simulated arm (the UR5e + 2F-85 stands in for the Mini 2), the
gripper's tool digital output drives the simulated gripper, and after every command that moves
the sim camera's frame is published to a frames directory (live_frames.publish), so `pfea run
--arm jaka --frames DIR` perceives the scene the emulated arm acts in.

Threading: a move runs on a worker thread (the controller answers "accepted" at once, like a real
one, and get_data reports ``inpos`` when it is done); every PyBullet call goes through
`sim_lock`. While a move runs, the reported TCP is the pose at its start; stop_program stops the
simulated arm at once.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from pfea_cli.config import Config, JakaSettings
from pfea_cli.emulator.jaka_emulated_arm import EmulatedArm
from pfea_cli.perception.camera import save_extrinsics
from pfea_cli.perception.live_frames import publish
from pfea_cli.robots.arm import ArmError, Pose
from pfea_cli.sim.world import World

log = logging.getLogger(__name__)

BLOCKED_M = 0.003
"""A move that ends further than this from its goal was blocked (the arm pushed into something):
reported as a protective stop, as a real controller's collision detection would."""


def _wrap(deg: float) -> float:
    return -((-deg + 180.0) % 360.0 - 180.0)


class SimBackedArm(EmulatedArm):
    """EmulatedArm whose motion and gripper are the simulator's (same replies, same units)."""

    def __init__(self, world: World, jaka: JakaSettings, frames_dir: str | Path | None) -> None:
        super().__init__(reach_mm=1000.0, speed_scale=1.0)
        self.world = world
        self.jaka = jaka
        self.frames_dir = Path(frames_dir) if frames_dir else None
        self.sim_lock = threading.RLock()
        self.seq = 0
        self._worker: threading.Thread | None = None
        self._cart = self._sim_cart()
        self.start = self.goal = list(self._cart)
        self.move_error = ""
        self.publish_frame()

    # --- state the EmulatedArm commands read ---

    def _sim_cart(self) -> list[float]:
        with self.sim_lock:
            pose = self.world.arm.tool_pose()
            st = p.getLinkState(
                self.world.arm.body,
                self.world.arm.tcp_link,
                computeForwardKinematics=True,
                physicsClientId=self.world.cid,
            )
        rx, ry, rz = (_wrap(math.degrees(a)) for a in p.getEulerFromQuaternion(st[5]))
        return [pose.x * 1000.0, pose.y * 1000.0, pose.z * 1000.0, rx, ry, rz]

    @property
    def moving(self) -> bool:
        return self._worker is not None and self._worker.is_alive()

    def tcp(self, now: float) -> list[float]:
        return list(self._cart)

    def inpos(self, now: float) -> bool:
        return not self.moving

    # --- motion ---

    def begin_move(self, goal: list[float], seconds: float, halt_after: float | None) -> None:
        dist_m = math.dist(self._cart[:3], goal[:3]) / 1000.0
        speed = dist_m / seconds if seconds > 0 and dist_m > 0 else None
        self.goal = list(goal)
        self.move_error = ""
        self._worker = threading.Thread(
            target=self._run_move, args=(list(goal), speed, halt_after), daemon=True
        )
        self._worker.start()

    def _run_move(self, goal: list[float], speed: float | None, halt_after: float | None) -> None:
        arm = self.world.arm
        target = Pose(goal[0] / 1000.0, goal[1] / 1000.0, goal[2] / 1000.0, math.radians(goal[5]))
        timer = None
        if halt_after is not None:
            timer = threading.Timer(halt_after, self._protective_halt)
            timer.start()
        try:
            with self.sim_lock:
                arm.move_tilted(target, _wrap(goal[3] - 180.0), goal[4], speed)
        except ArmError as exc:
            self.move_error = str(exc)
            if "stopped by request" not in str(exc):
                # A move the stand-in cannot make is what a real arm reports as a protective stop.
                log.info("emulator: sim move failed (%s): protective stop", exc)
                self.protective_stop = True
        finally:
            if timer is not None:
                timer.cancel()
            arm.clear_stop()
            cart = self._sim_cart()
            short_mm = math.dist(cart[:3], goal[:3])
            if short_mm > BLOCKED_M * 1000.0 and not self.move_error:
                self.move_error = f"the simulated arm stopped {short_mm:.0f} mm short of the goal"
                self.protective_stop = True
            self._cart = cart
            self.publish_frame()

    def _protective_halt(self) -> None:
        log.info("emulator: injected protective stop during a sim move")
        self.protective_stop = True
        self.world.arm.stop()

    def halt(self) -> None:
        worker = self._worker
        if worker is not None and worker.is_alive():
            self.world.arm.stop()
            worker.join(timeout=5.0)
        self.goal = list(self._cart)

    # --- the gripper on the tool digital output ---

    def _dispatch(self, name: str, req: dict[str, Any], halt_after: float | None) -> dict[str, Any]:
        before = list(self.tool_dout)
        reply = super()._dispatch(name, req, halt_after)
        j = self.jaka
        if (
            name == "set_digital_output"
            and reply.get("errorCode") == "0"
            and req.get("type") == j.gripper_output_type
            and req.get("index") == j.gripper_output_index
        ):
            if self.moving:
                self.halt()
            close = self.tool_dout[j.gripper_output_index] == j.gripper_close_value
            with self.sim_lock:
                if close:
                    held = self.world.arm.close_gripper()
                else:
                    self.world.arm.open_gripper()
                    held = False
            if 0 <= j.gripper_sense_input < len(self.tool_din):
                self.tool_din[j.gripper_sense_input] = int(held)
            if before != self.tool_dout or close:
                self._cart = self._sim_cart()
                self.publish_frame()
        return reply

    def state(self) -> dict[str, Any]:
        out = super().state()
        if self.move_error:
            out["errmsg"] = self.move_error
        return out

    # --- camera ---

    def publish_frame(self) -> None:
        if self.frames_dir is None:
            return
        with self.sim_lock:
            frame = self.world.render()
            ids = {b: n for n, b in self.world.bodies.items()}
        self.seq += 1
        publish(
            self.frames_dir,
            self.seq,
            frame.rgb,
            np.asarray(frame.depth, dtype=np.float32),
            self.world.camera.intrinsics,
            seg=frame.seg,
            identities=ids,
        )

    def wait_idle(self, timeout_s: float = 10.0) -> None:
        deadline = time.monotonic() + timeout_s
        while self.moving and time.monotonic() < deadline:
            time.sleep(0.01)


def sim_backend(
    cfg: Config, scene: int, seed: int, frames_dir: str | Path | None
) -> tuple[SimBackedArm, Path | None]:
    """Scene `scene` laid out from `seed` behind the emulator; with a frames directory, also the
    sim camera's true extrinsics as `DIR/sim_extrinsics.json` (the emulator path's calibration)."""
    from pfea_cli.sim.scenes import build_scene

    world = build_scene(cfg, scene, seed)
    try:
        backend = SimBackedArm(world, cfg.jaka, frames_dir)
    except Exception:
        world.close()
        raise
    if frames_dir is None:
        return backend, None
    path = Path(frames_dir) / "sim_extrinsics.json"
    save_extrinsics(path, world.camera.cam_to_world, source="simulator ground truth")
    return backend, path
