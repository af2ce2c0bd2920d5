"""Audio: the input and output devices `[audio]` names (or the system's), and the input's level
over `[audio] calibration_s` with the threshold the endpointer would pick from it."""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np

from pfea_cli.audio.capture import (
    AudioError,
    DeviceInfo,
    MicSource,
    device_arg,
    list_devices,
    sounddevice_module,
)
from pfea_cli.audio.endpoint import SILENCE_DBFS, Endpointer, level_dbfs
from pfea_cli.config import AudioSettings
from pfea_cli.doctor.report import Check, Context, fail, ok, skip, warn
from pfea_cli.messages import AudioChunk

AREA = "audio"
OUTPUT_RATE = 22050
"""The rate the speaker stream is opened at (audio/playback.py: SpeakerSink)."""
NOISY_THRESHOLD_DBFS = -20.0
"""A threshold above this means ordinary speech (about -30 to -15 dBFS) may never trigger."""
READ_GRACE_S = 5.0
"""Seconds beyond the measurement itself to wait for a device to deliver (PulseAudio is slow
to start a stream)."""
DEVICES_FIX = "`pfea devices` lists them; set [audio] device (or pass --device)"


def checks(ctx: Context) -> list[Check]:
    if not ctx.mic and not ctx.speaker:
        return [
            skip(AREA, "input device", "not used (the input is a WAV file)"),
            skip(AREA, "output device", "not used (the output is a WAV file)"),
        ]
    try:
        devices = list_devices()
    except AudioError as exc:
        return [
            fail(AREA, "devices", str(exc).split(";")[0], "apt-get install libportaudio2"),
        ]
    a = ctx.cfg.audio
    found_in = _device_check(devices, a.device, "input", ctx.mic, a.rate)
    out = [found_in, _device_check(devices, a.output_device, "output", ctx.speaker, OUTPUT_RATE)]
    if ctx.quick:
        return out
    if found_in.status != "ok" or not ctx.mic:
        out.append(skip(AREA, "input level", "not measured: no usable input device"))
    else:
        out.append(input_level(a))
    return out


def _device_check(
    devices: list[DeviceInfo], wanted: str, kind: str, needed: bool, rate: int
) -> Check:
    name = f"{kind} device"
    if not needed:
        return skip(AREA, name, f"not used (the {kind} is a WAV file)")
    key = "device" if kind == "input" else "output_device"
    channels = [d for d in devices if (d.inputs if kind == "input" else d.outputs) > 0]
    if not channels:
        what = "a microphone" if kind == "input" else "speakers or headphones"
        return fail(
            AREA,
            name,
            f"no {kind} device: PortAudio sees none",
            f"connect {what} (or start PulseAudio); then `pfea devices` lists it",
        )
    known = ", ".join(f"{d.index}: {d.name}" for d in channels)
    try:
        info = _resolve(wanted, kind, rate)
    except AudioError as exc:
        return fail(AREA, name, str(exc), f"set [audio] {key} to one of: {known}")
    default_rate = float(info["default_samplerate"])
    chans = int(info["max_input_channels" if kind == "input" else "max_output_channels"])
    how = f"[audio] {key} = {wanted!r}" if wanted else "system default"
    return ok(
        AREA,
        name,
        f"{info['name']} ({how}), {chans} ch, {default_rate:.0f} Hz",
        device=str(info["name"]),
        channels=chans,
        default_rate=default_rate,
    )


def _resolve(wanted: str, kind: str, rate: int) -> Any:
    """sounddevice's own lookup (names match by substring), then whether it takes pfea's format
    (mono float32 at `rate`)."""
    sd = sounddevice_module()
    device = device_arg(wanted)
    check = sd.check_input_settings if kind == "input" else sd.check_output_settings
    try:
        info = sd.query_devices(device, kind=kind)
        check(device=device, channels=1, dtype="float32", samplerate=rate)
    except (ValueError, sd.PortAudioError) as exc:
        which = repr(wanted) if wanted else "the default"
        raise AudioError(f"{kind} device {which} is not usable: {exc}") from None
    return info


def input_level(a: AudioSettings) -> Check:
    """Record `calibration_s` from the input, as the endpointer's calibration would."""
    name = "input level"
    ep = Endpointer(a)
    # the endpointer decides per frame: whole frames, enough of them to cover calibration_s
    frames = math.ceil(round(a.calibration_s * a.rate) / ep.frame_len)
    try:
        samples = record(a, frames * ep.frame_len)
    except AudioError as exc:
        return fail(AREA, name, str(exc).split(";")[0], DEVICES_FIX)
    ep.feed(AudioChunk(samples, a.rate))
    if ep.noise_dbfs is None:
        raise AssertionError(f"the endpointer did not calibrate on {len(samples)} samples")
    level = float(level_dbfs(samples))
    noise, thr = float(ep.noise_dbfs), float(ep.threshold_dbfs)
    peak = float(np.max(np.abs(samples))) if len(samples) else 0.0
    data: dict[str, Any] = {"level_dbfs": round(level, 1), "noise_dbfs": round(noise, 1)}
    data |= {"threshold_dbfs": round(thr, 1), "peak": round(peak, 4), "seconds": a.calibration_s}
    measured = (
        f"noise {_db(noise)} over {a.calibration_s:g} s; the endpointer would start recording "
        f"above {_db(thr)}"
    )
    if level <= SILENCE_DBFS + 1.0:
        return warn(
            AREA,
            name,
            f"{measured}, but the input is digital silence: a muted microphone, or the monitor "
            "of an output nobody speaks into",
            "unmute the microphone (pavucontrol or alsamixer) or choose a real one: " + DEVICES_FIX,
            **data,
        )
    if thr > NOISY_THRESHOLD_DBFS:
        return warn(
            AREA,
            name,
            f"{measured}: so loud that speech may never rise above it",
            "lower the input gain (pavucontrol or alsamixer), move the microphone away from the "
            "noise, or lower [audio] threshold_margin_db",
            **data,
        )
    return ok(AREA, name, measured, **data)


def _db(value: float) -> str:
    return f"{value:.1f} dBFS"


def record(a: AudioSettings, want: int) -> np.ndarray:
    """`want` samples of input at `rate`; AudioError when the device delivers too few."""
    mic = MicSource(a.device, a.rate, a.chunk_s)
    limit = want / a.rate + READ_GRACE_S
    # MicSource.chunks() waits for the device without end; close it from outside at the limit.
    timer = threading.Timer(limit, mic.close)
    got: list[np.ndarray] = []
    n = 0
    t0 = time.monotonic()
    mic.open()
    timer.start()
    try:
        for chunk in mic.chunks():
            got.append(np.asarray(chunk.samples, dtype=np.float32))
            n += len(chunk.samples)
            if n >= want:
                break
    finally:
        timer.cancel()
        mic.close()
    if n < want:
        raise AudioError(
            f"the input delivered {n / a.rate:.2f} s of audio in {time.monotonic() - t0:.1f} s "
            f"(wanted {want / a.rate:.2f} s); is another program holding it?"
        )
    return np.concatenate(got)[:want]
