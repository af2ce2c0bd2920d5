#!/usr/bin/env bash
# Start a PulseAudio server with a 16 kHz mono null sink 'pfea' whose monitor is the default
# source, so sounddevice (PortAudio -> ALSA 'pulse' plugin) has real input and output devices.
# Idempotent. Needs: apt-get install pulseaudio pulseaudio-utils libasound2-plugins libportaudio2
# Tests find the server through PFEA_PULSE_DIR (default /tmp/pfea-pulse), see tests/support/voice.py.
set -euo pipefail

dir="${PFEA_PULSE_DIR:-/tmp/pfea-pulse}"
mkdir -p "$dir"
chmod 700 "$dir"
export XDG_RUNTIME_DIR="$dir"
export PULSE_SERVER="unix:$dir/pulse/native"

for tool in pulseaudio pactl; do
  command -v "$tool" >/dev/null || {
    echo "pulse.sh: $tool missing; apt-get install pulseaudio pulseaudio-utils libasound2-plugins" >&2
    exit 1
  }
done

if ! pactl info >/dev/null 2>&1; then
  # As root, pulseaudio warns but runs in per-user mode; --system would need a 'pulse' user and
  # its own socket path. -n: no default.pa (no hardware probing in containers); exit-idle -1:
  # stay up between test runs.
  pulseaudio --daemonize=yes --exit-idle-time=-1 --disallow-exit -n \
    --load="module-native-protocol-unix" 2> >(grep -v "not intended to be run as root" >&2)
  for _ in $(seq 50); do
    pactl info >/dev/null 2>&1 && break
    sleep 0.1
  done
  pactl info >/dev/null || { echo "pulse.sh: the PulseAudio server did not come up" >&2; exit 1; }
fi

if ! pactl list short sinks | awk '{print $2}' | grep -qx pfea; then
  pactl load-module module-null-sink sink_name=pfea rate=16000 channels=1 \
    sink_properties=device.description=pfea >/dev/null
fi
pactl set-default-sink pfea
pactl set-default-source pfea.monitor
echo "pulse.sh: null sink 'pfea' (16 kHz mono) up; export PULSE_SERVER=$PULSE_SERVER"
