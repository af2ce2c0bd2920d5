"""espeak-ng: the last-resort voice (robotic, but it is a small apt package and always works)."""

from __future__ import annotations

import logging
import shutil
import subprocess

import numpy as np

from pfea_cli.config import TtsSettings
from pfea_cli.messages import AudioChunk
from pfea_cli.speech.tts import TtsError, Voice

log = logging.getLogger(__name__)

WORDS_PER_MINUTE = 175
"""espeak-ng's normal speaking rate; `speed` in the voice file scales it."""


class EspeakSpeaker:
    name = "espeak"

    def __init__(self, voice: Voice, settings: TtsSettings) -> None:
        binary = shutil.which("espeak-ng") or shutil.which("espeak")
        if binary is None:
            raise TtsError("voice engine 'espeak' needs espeak-ng; `apt-get install espeak-ng`")
        self.binary: str = binary
        self.voice = voice.speaker or "en-us"
        self.wpm = round(WORDS_PER_MINUTE * (voice.speed if voice.speed > 0 else 1.0))
        self.timeout_s = settings.timeout_s

    def synthesize(self, text: str) -> AudioChunk:
        try:
            proc = subprocess.run(
                [self.binary, "-v", self.voice, "-s", str(self.wpm), "--stdout", text],
                capture_output=True,
                timeout=self.timeout_s,
                check=False,
            )
        except subprocess.TimeoutExpired:
            raise TtsError(f"espeak-ng took over {self.timeout_s} s (tts.timeout_s)") from None
        if proc.returncode != 0 or len(proc.stdout) < 44:
            err = proc.stderr.decode(errors="replace").strip()
            raise TtsError(
                f"espeak-ng failed ({err or proc.returncode}); check `espeak-ng "
                f"--voices` for voice '{self.voice}'"
            )
        data = proc.stdout
        # espeak-ng writes a streaming WAV header whose sizes are 0x7fffffff; read the fmt chunk
        # for the rate and take everything after the 'data' tag as 16-bit PCM.
        rate = int.from_bytes(data[24:28], "little")
        start = data.find(b"data", 12) + 8
        pcm = np.frombuffer(data[start : start + (len(data) - start) // 2 * 2], dtype="<i2")
        return AudioChunk(pcm.astype(np.float32) / 32768.0, rate)
