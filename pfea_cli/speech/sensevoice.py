"""SenseVoice-Small through `funasr.AutoModel`: the paper's ASR (FunAudioLLM).

`asr.model` is a hub id (`iic/SenseVoiceSmall`, for machines with network) or a local directory.
funasr and torch are imported only when this engine is built (~10 s). SenseVoice writes its
language, emotion and audio event as tags before the text (`<|en|><|NEUTRAL|><|Speech|><|woitn|>
pick up the apple`); `rich_transcription_postprocess` turns them into emoji, so the tags are read
from the raw output first and kept in the Transcript, and the emoji are dropped from the text.
"""

from __future__ import annotations

import json
import logging
import re
import time
from pathlib import Path

from pfea_cli.config import AsrSettings
from pfea_cli.messages import AsrHints, Transcript, Utterance
from pfea_cli.speech.asr import AsrError

log = logging.getLogger(__name__)

LANGUAGES = {"auto", "zh", "en", "yue", "ja", "ko", "nospeech"}
EMOTIONS = {"HAPPY", "SAD", "ANGRY", "NEUTRAL", "FEARFUL", "DISGUSTED", "SURPRISED", "EMO_UNKNOWN"}
EVENTS = {
    "Speech",
    "BGM",
    "Applause",
    "Laughter",
    "Cry",
    "Sneeze",
    "Breath",
    "Cough",
    "Sing",
    "Speech_Noise",
    "Event_UNK",
    "GBG",
}
EMOJI = set("😊😔😡😰🤢😮🎼👏😀😭🤧😷❓")
_TAG = re.compile(r"<\|([^|<>]+)\|>")


def read_tags(raw: str) -> tuple[str, str, str]:
    """(language, emotion, event) named in SenseVoice's raw output; '' where absent."""
    lang = emo = event = ""
    for tag in _TAG.findall(raw):
        if tag in LANGUAGES and not lang:
            lang = tag
        elif tag in EMOTIONS and not emo:
            emo = tag
        elif tag in EVENTS and not event:
            event = tag
    return lang, emo, event


def check_model_dir(path: Path) -> None:
    """funasr loads a directory with configuration.json but no model.pt with random weights and
    only prints a warning; refuse it, naming the missing file."""
    conf = path / "configuration.json"
    if not conf.is_file():
        if not (path / "config.yaml").is_file():
            raise AsrError(
                f"{path} is not a SenseVoice model directory (no configuration.json "
                f"or config.yaml); download iic/SenseVoiceSmall into it"
            )
        needed = ["config.yaml", "model.pt"]
    else:
        try:
            metas = json.loads(conf.read_text(encoding="utf-8")).get("file_path_metas", {})
        except json.JSONDecodeError as exc:
            raise AsrError(f"{conf} is not valid JSON ({exc}); re-download the model") from None
        needed = [metas.get("init_param", "model.pt"), metas.get("config", "config.yaml")]
        for sub in ("tokenizer_conf", "frontend_conf"):
            needed += [v for v in metas.get(sub, {}).values() if isinstance(v, str)]
    for name in needed:
        if not (path / name).is_file():
            raise AsrError(
                f"SenseVoice model directory {path} has no {name}; copy it there "
                f"(funasr would otherwise run with random weights)"
            )


class SenseVoiceTranscriber:
    name = "sensevoice"

    def __init__(self, settings: AsrSettings) -> None:
        self.settings = settings
        model = settings.model if settings.model not in ("", "base", "tiny.en") else ""
        if not model:
            raise AsrError(
                "asr.engine 'sensevoice' needs asr.model: a local SenseVoiceSmall "
                "directory, or 'iic/SenseVoiceSmall' on a machine with network"
            )
        local = Path(model).expanduser()
        looks_local = local.exists() or model.startswith((".", "/", "~"))
        if looks_local:
            if not local.is_dir():
                raise AsrError(f"SenseVoice model directory {local} not found")
            check_model_dir(local)
            model = str(local)
        if settings.language not in LANGUAGES:
            raise AsrError(
                f"asr.language '{settings.language}' is not one SenseVoice knows; "
                f"use one of {', '.join(sorted(LANGUAGES - {'nospeech'}))}"
            )
        t0 = time.perf_counter()
        from funasr import AutoModel
        from funasr.utils.postprocess_utils import rich_transcription_postprocess

        self._post = rich_transcription_postprocess
        kwargs = dict(
            model=model,
            device=settings.device,
            disable_update=True,
            disable_pbar=True,
            log_level="ERROR",
        )
        if settings.threads:
            kwargs["ncpu"] = settings.threads
        try:
            self.model = AutoModel(**kwargs)
        except Exception as exc:  # funasr raises bare Exception/AssertionError for bad models
            raise AsrError(f"funasr could not load SenseVoice from {model}: {exc}") from None
        log.info("loaded SenseVoice %s in %.1f s", model, time.perf_counter() - t0)
        self.last_raw = ""

    def transcribe(self, utterance: Utterance, hints: AsrHints | None = None) -> Transcript:
        # SenseVoice takes no prompt: the hints are unused; the agent's near-miss hearing
        # corrects the transcript towards what is visible.
        if utterance.rate != 16000:
            raise AsrError(f"SenseVoice needs 16 kHz audio, got {utterance.rate} Hz")
        t0 = time.perf_counter()
        try:
            res = self.model.generate(
                input=utterance.samples,
                cache={},
                language=self.settings.language,
                use_itn=self.settings.use_itn,
                batch_size_s=60,
                disable_pbar=True,
            )
        except Exception as exc:
            raise AsrError(
                f"SenseVoice failed on a {utterance.seconds:.1f} s utterance: {exc}"
            ) from None
        compute = time.perf_counter() - t0
        raw = res[0]["text"] if res else ""
        self.last_raw = raw
        lang, emo, event = read_tags(raw)
        text = "".join(c for c in self._post(raw) if c not in EMOJI).strip()
        return Transcript(
            text=text,
            engine=self.name,
            language=lang,
            emotion=emo,
            event=event,
            audio_s=utterance.seconds,
            compute_s=compute,
        )
