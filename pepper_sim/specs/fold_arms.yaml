# Fold arms: the upper arms hanging, both forearms folding in across the belly until they cross, held,
# then unfolding: forearms in front of the body (they occlude each other and the torso's markers).
label: fold_arms
description: both forearms folding in across the belly until they cross, held, then unfolding
frames: [27, 33]
time_shift: 0.06
repeat_prob: 0.28
noise_deg: 1.5
hand_open: {fraction: 0.3, mean_run: 6}
forearm: {L: lowered, R: lowered}
joints:
  LShoulderRoll:
    keyframes: [[0, 12], [0.3, 22], [0.7, 22], [1, 12]]
    offset: [-4, 4]
    scale: [0.5, 1.5]
  LElbowRoll:
    keyframes: [[0, -10], [0.3, -112], [0.7, -112], [1, -12]]
    offset: [-6, 6]
    scale: [0.9, 1.05]
  RShoulderRoll:
    keyframes: [[0, -12], [0.3, -22], [0.7, -22], [1, -12]]
    offset: [-4, 4]
    scale: [0.5, 1.5]
  RElbowRoll:
    keyframes: [[0, 10], [0.3, 112], [0.7, 112], [1, 12]]
    offset: [-6, 6]
    scale: [0.9, 1.05]
