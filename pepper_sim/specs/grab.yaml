# Grab: both forearms raised in front of the shoulders (the elbows bent up, hands by the head), held,
# while the hands open and close quickly: a held pose whose motion is in the hands.
label: grab
description: both forearms raised by the head and held, the hands opening and closing quickly
frames: [27, 33]
time_shift: 0.04
repeat_prob: 0.28
noise_deg: 0.6
hand_open: {fraction: 0.5, mean_run: 2}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 62], [1, 62]]
    offset: [-15, 15]
    sine: {amplitude: [1, 6], periods: 1}
  LElbowRoll:
    keyframes: [[0, -100], [1, -100]]
    offset: [-21, 21]
    sine: {amplitude: [1, 6], periods: 1}
  RShoulderRoll:
    keyframes: [[0, -62], [1, -62]]
    offset: [-15, 15]
    sine: {amplitude: [1, 6], periods: 1}
  RElbowRoll:
    keyframes: [[0, 100], [1, 100]]
    offset: [-21, 21]
    sine: {amplitude: [1, 6], periods: 1}
