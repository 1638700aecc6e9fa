# Pump: the person's left upper arm (the robot-right columns) held out horizontally, its forearm pumping
# up and down fast (four times), the other arm hanging: one arm, a fast oscillation of the elbow.
label: pump
description: one upper arm held out sideways, its forearm pumping up and down fast (four times), the other arm down
frames: [27, 33]
time_shift: 0.04
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.2, mean_run: 5}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 10], [1, 10]]
    offset: [-4, 4]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  LElbowRoll:
    keyframes: [[0, -8], [1, -8]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -76], [1, -76]]
    offset: [-6, 6]
    sine: {amplitude: [0, 4], periods: 4}
  RElbowRoll:
    keyframes: [[0, 75], [1, 75]]
    offset: [-6, 6]
    sine: {amplitude: [40, 52], periods: 4, phase: [0, 0.1]}
