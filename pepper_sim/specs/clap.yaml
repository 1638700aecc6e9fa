# Clap (a fourth class, not in the real data): upper arms down, forearms folded inward in front of
# the belly, the hands meeting three times. The forearms cross the body and each other, so markers
# get occluded: the extraction must cope.
label: clap
description: hands clapping in front of the body (three claps), forearms crossing the torso
frames: [27, 33]
time_shift: 0.05
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.9, mean_run: 8}
forearm: {L: lowered, R: lowered}
joints:
  LShoulderRoll:
    keyframes: [[0, 16], [1, 16]]
    offset: [-4, 4]
    sine: {amplitude: [0, 4], periods: 3}
  LElbowRoll:
    keyframes: [[0, -46], [0.167, -72], [0.333, -46], [0.5, -72], [0.667, -46], [0.833, -72], [1, -46]]
    offset: [-5, 5]
    scale: [0.8, 1.1]
  RShoulderRoll:
    keyframes: [[0, -16], [1, -16]]
    offset: [-4, 4]
    sine: {amplitude: [0, 4], periods: 3}
  RElbowRoll:
    keyframes: [[0, 46], [0.167, 72], [0.333, 46], [0.5, 72], [0.667, 46], [0.833, 72], [1, 46]]
    offset: [-5, 5]
    scale: [0.8, 1.1]
