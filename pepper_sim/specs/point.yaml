# Point: the person's left arm (the robot-right columns) lifted straight out to the side and held there,
# the other arm hanging. A one-arm held pose.
label: point
description: one straight arm lifted to the side and held (pointing), the other arm hanging
frames: [27, 33]
time_shift: 0.06
repeat_prob: 0.28
noise_deg: 0.6
hand_open: {fraction: 0.8, mean_run: 8}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 12], [1, 12]]
    offset: [-4, 4]
    sine: {amplitude: [0, 3], periods: 1}
  LElbowRoll:
    keyframes: [[0, -6], [1, -6]]
    offset: [-5, 4]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -14], [0.25, -78], [1, -80]]
    offset: [-5, 5]
    scale: [0.7, 1.2]
    sine: {amplitude: [0, 4], periods: 1}
  RElbowRoll:
    keyframes: [[0, 6], [0.25, 8], [1, 6]]
    offset: [-4, 6]
    sine: {amplitude: [0.5, 5], periods: 1.5}
