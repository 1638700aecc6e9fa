# Arms up: both straight arms raised straight up over the head and held there (the shoulder convention
# continued past horizontal: 180 = straight up), swaying a little.
label: arms_up
description: both straight arms raised over the head and held, swaying a little
frames: [27, 33]
time_shift: 0.05
repeat_prob: 0.28
noise_deg: 0.6
hand_open: {fraction: 0.85, mean_run: 8}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 166], [1, 166]]
    offset: [-12, 9]
    sine: {amplitude: [1, 5], periods: 1}
  LElbowRoll:
    keyframes: [[0, -8], [1, -8]]
    offset: [-9, 7.5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -166], [1, -166]]
    offset: [-9, 12]
    sine: {amplitude: [1, 5], periods: 1}
  RElbowRoll:
    keyframes: [[0, 8], [1, 8]]
    offset: [-7.5, 9]
    sine: {amplitude: [0.5, 5], periods: 1.5}
