# Reach up: the person's right arm (the robot-left columns) swung up sideways past horizontal to over the
# head and back down once, the other arm hanging: one arm, overhead, through the whole circle's upper half.
label: reach_up
description: one straight arm swung up sideways over the head and back down, the other arm hanging
frames: [27, 33]
time_shift: 0.08
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.6, mean_run: 5}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 12], [0.45, 160], [0.55, 160], [1, 14]]
    offset: [-5, 5]
    scale: [0.9, 1.08]
  LElbowRoll:
    keyframes: [[0, -8], [0.5, -14], [1, -8]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -12], [1, -12]]
    offset: [-4, 4]
    sine: {amplitude: [0, 3], periods: 1}
  RElbowRoll:
    keyframes: [[0, 6], [1, 6]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
