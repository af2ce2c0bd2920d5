"""`pfea doctor`: what works on this machine for the current config, and how to fix what doesn't.

One small module per area (audio, asr, tts, llm, arm, camera, config values), each a function
`checks(ctx) -> list[Check]`; report.py runs them and decides the exit code. Every check is
read-only: no arm motion, no files written, no model joined or downloaded.
"""
