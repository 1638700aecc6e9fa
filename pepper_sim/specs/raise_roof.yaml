# Raise the roof: both upper arms raised over the head, the forearms pushing up three times together
# (the elbows bending and straightening in phase): two arms, overhead, symmetric, periodic.
label: raise_roof
description: both arms over the head, pushing up three times (the elbows bending and straightening together)
frames: [27, 33]
time_shift: 0.06
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.8, mean_run: 8}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 140], [1, 140]]
    offset: [-8, 8]
    sine: {amplitude: [2, 8], periods: 3}
  LElbowRoll:
    keyframes: [[0, -70], [0.167, -15], [0.333, -70], [0.5, -15], [0.667, -70], [0.833, -15], [1, -70]]
    offset: [-6, 6]
    scale: [0.85, 1.1]
  RShoulderRoll:
    keyframes: [[0, -140], [1, -140]]
    offset: [-8, 8]
    sine: {amplitude: [2, 8], periods: 3}
  RElbowRoll:
    keyframes: [[0, 70], [0.167, 15], [0.333, 70], [0.5, 15], [0.667, 70], [0.833, 15], [1, 70]]
    offset: [-6, 6]
    scale: [0.85, 1.1]
