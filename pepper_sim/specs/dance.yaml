# Dance: both arms raised to the sides, both forearms swaying together (one and a half swings).
label: dance
description: both arms up, the elbows flexing in counter-phase
frames: [27, 33]
time_shift: 0.09
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.47, mean_run: 4}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 55], [0.55, 65], [1, 61]]
    offset: [-5, 10]
    sine: {amplitude: [1.5, 7.5], periods: 1.5}
  LElbowRoll:
    keyframes: [[0, -124], [0.08, -127], [0.3, -38], [0.6, -132], [0.92, -32], [1, -32]]
    offset: [-4, 7]
    scale: [0.84, 1.18]
  RShoulderRoll:
    keyframes: [[0, -70], [0.15, -80], [1, -82]]
    offset: [-3, 0]
    sine: {amplitude: [4, 14.5], periods: 1.5}
  RElbowRoll:
    keyframes: [[0, 118], [0.3, 140], [0.6, 38], [0.92, 136], [1, 136]]
    offset: [-12, 1]
    scale: [0.85, 1.1]
styles:
  reach:                  # a few demonstrators open their arms wider (as in the real test set)
    share: 0.05
    LShoulderRoll: {offset: 30}
    LElbowRoll: {offset: 40}
    RShoulderRoll: {offset: 20}
    RElbowRoll: {offset: -38}
