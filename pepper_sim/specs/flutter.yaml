# Flutter: both straight arms held half raised and flapping fast and small together (five beats in three
# seconds): a fast symmetric oscillation.
label: flutter
description: both straight arms half raised, flapping fast and small together (five beats)
frames: [27, 33]
time_shift: 0.04
repeat_prob: 0.28
noise_deg: 1.2
hand_open: {fraction: 0.7, mean_run: 6}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 48], [1, 48]]
    offset: [-6, 6]
    sine: {amplitude: [9, 15], periods: 5, phase: [0, 0.1]}
  LElbowRoll:
    keyframes: [[0, -10], [1, -10]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -48], [1, -48]]
    offset: [-6, 6]
    sine: {amplitude: [9, 15], periods: 5, phase: [0.5, 0.6]}
  RElbowRoll:
    keyframes: [[0, 10], [1, 10]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
