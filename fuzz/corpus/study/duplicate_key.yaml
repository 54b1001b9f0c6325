joint: j.yaml
report:
  playback_frames: 3
report:
  playback_frames: 4
