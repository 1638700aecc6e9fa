# Arms out: both straight arms lifted to the sides together and held at about horizontal (a T), a
# two-arm symmetric held pose.
label: arms_out
description: both straight arms lifted sideways to horizontal and held (a T)
frames: [27, 33]
time_shift: 0.06
repeat_prob: 0.28
noise_deg: 0.6
hand_open: {fraction: 0.85, mean_run: 8}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 14], [0.3, 82], [1, 84]]
    offset: [-9, 4.5]
    scale: [0.85, 1.1]
  LElbowRoll:
    keyframes: [[0, -5], [1, -8]]
    offset: [-9, 6]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -14], [0.3, -82], [1, -84]]
    offset: [-4.5, 9]
    scale: [0.85, 1.1]
  RElbowRoll:
    keyframes: [[0, 5], [1, 8]]
    offset: [-6, 9]
    sine: {amplitude: [0.5, 5], periods: 1.5}
