# Fly: both straight arms flapping once at the sides, up to about horizontal and back down.
label: fly
description: both arms flapping at the sides (one flap)
frames: [27, 33]
time_shift: 0.15
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.15, mean_run: 3}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 11], [0.1, 14], [0.4, 76], [0.75, 12], [1, 10]]
    offset: [-4, 10]
    scale: [0.95, 1.3]
  LElbowRoll:
    keyframes: [[0, -6], [0.4, -15], [0.8, -6], [1, -5]]
    offset: [-8, 5]
    sine: {amplitude: [2, 10], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -13], [0.1, -16], [0.4, -82], [0.75, -16], [1, -14]]
    offset: [-8, 2]
    scale: [0.97, 1.3]
  RElbowRoll:
    keyframes: [[0, 4], [0.4, 7], [1, 4]]
    offset: [-4, 6]
    sine: {amplitude: [0.5, 6], periods: 1.5}
styles:
  soar:                   # a few demonstrators keep their arms higher (as in the real test set)
    share: 0.05
    LShoulderRoll: {offset: 22, scale: -0.2}
    RShoulderRoll: {offset: -22, scale: -0.2}
