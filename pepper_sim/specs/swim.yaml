# Swim: both arms (the elbows a little bent) swinging up and down at the sides in counter-phase (one up while the other is
# down), twice: a two-arm counter-phase oscillation.
label: swim
description: both arms, elbows a little bent, swinging up and down in counter-phase (one up while the other is down), twice
frames: [27, 33]
time_shift: 0.05
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.4, mean_run: 4}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 52], [1, 52]]
    offset: [-5, 5]
    sine: {amplitude: [28, 36], periods: 2, phase: [0, 0.05]}
  LElbowRoll:
    keyframes: [[0, -38], [1, -38]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
  RShoulderRoll:
    keyframes: [[0, -52], [1, -52]]
    offset: [-5, 5]
    sine: {amplitude: [28, 36], periods: 2, phase: [0, 0.05]}
  RElbowRoll:
    keyframes: [[0, 38], [1, 38]]
    offset: [-5, 5]
    sine: {amplitude: [0.5, 5], periods: 1.5}
