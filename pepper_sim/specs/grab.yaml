# Grab: both arms lifted from hanging until the forearms stand up by the head (the elbows bent up), held
# there while the hands open and close quickly: a held pose whose motion is in the hands.
label: grab
description: both forearms lifted up by the head and held, the hands opening and closing quickly
frames: [27, 33]
time_shift: 0.04
repeat_prob: 0.28
noise_deg: 0.6
hand_open: {fraction: 0.5, mean_run: 2}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 12], [0.25, 60], [1, 62]]
    offset: [-6, 6]
    scale: [0.8, 1.15]
    sine: {amplitude: [1, 6], periods: 1}
  LElbowRoll:
    keyframes: [[0, -10], [0.25, -98], [1, -100]]
    offset: [-8, 8]
    scale: [0.8, 1.15]
    sine: {amplitude: [1, 6], periods: 1}
  RShoulderRoll:
    keyframes: [[0, -12], [0.25, -60], [1, -62]]
    offset: [-6, 6]
    scale: [0.8, 1.15]
    sine: {amplitude: [1, 6], periods: 1}
  RElbowRoll:
    keyframes: [[0, 10], [0.25, 98], [1, 100]]
    offset: [-8, 8]
    scale: [0.8, 1.15]
    sine: {amplitude: [1, 6], periods: 1}
