# Arms up: both straight arms raised sideways from hanging to straight over the head and held there
# (the shoulder convention continued past horizontal: 180 = straight up).
label: arms_up
description: both straight arms raised sideways over the head and held there
frames: [27, 33]
time_shift: 0.06
repeat_prob: 0.28
noise_deg: 0.6
hand_open: {fraction: 0.85, mean_run: 8}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 12], [0.3, 166], [1, 168]]
    offset: [-8, 6]
    scale: [0.9, 1.05]
  LElbowRoll:
    keyframes: [[0, -8], [1, -8]]
    offset: [-9, 7.5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -12], [0.3, -166], [1, -168]]
    offset: [-6, 8]
    scale: [0.9, 1.05]
  RElbowRoll:
    keyframes: [[0, 8], [1, 8]]
    offset: [-7.5, 9]
    sine: {amplitude: [0.5, 5], periods: 1.5}
