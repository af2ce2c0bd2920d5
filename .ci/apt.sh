#!/usr/bin/env bash
# The system packages the tests need: PortAudio, espeak-ng, sox, PulseAudio for the null sink
# that .ci/pulse.sh starts, and xvfb for the --gui test (tests/e2e/test_gui.py). Runs as root
# (a container has no sudo) or through sudo as a user.
set -euo pipefail
sudo=""
[ "$(id -u)" = 0 ] || sudo=sudo
$sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
  libportaudio2 espeak-ng sox pulseaudio pulseaudio-utils libasound2-plugins xvfb >/dev/null
