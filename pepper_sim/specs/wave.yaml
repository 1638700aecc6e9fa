# Wave: the person's right arm (the robot-left columns) raised to the side, the forearm swinging
# up and down about twice, the other arm hanging. Templates follow the real training data's
# time-normalised means (ICDL 2022, 20 demos); ranges are set so the synthetic features fill the
# real per-class intervals (see pepper_sim/README.md, section Synthetic demonstrator).
label: wave
description: one arm up, the forearm oscillating (two swings), the other arm down
frames: [27, 33]          # poses at 10 fps, as in the paper
time_shift: 0.09          # phase deviation: template shifted by up to 9 % of the sequence
repeat_prob: 0.28         # the real camera repeats ~28 % of its frames
noise_deg: 1.2            # small per-frame noise (degrees)
hand_open: {fraction: 0.68, mean_run: 5}
forearm: {L: raised, R: raised}
joints:
  LShoulderRoll:
    keyframes: [[0, 44], [0.1, 56], [0.22, 68], [0.6, 71], [1, 68]]
    offset: [-12, 18]
    scale: [0.35, 1.27]
    sine: {amplitude: [3, 10], periods: 2}
  LElbowRoll:
    keyframes: [[0, -25], [0.26, -140], [0.52, -26], [0.86, -138], [1, -136]]
    offset: [-3, 11]
    scale: [1.02, 1.09]
  RShoulderRoll:
    keyframes: [[0, -15], [1, -15]]
    offset: [-2.2, 2.6]
    sine: {amplitude: [1, 9], periods: 1}
  RElbowRoll:
    keyframes: [[0, 6], [1, 6]]
    offset: [-6.5, 7]
    sine: {amplitude: [0, 8], periods: 2}
styles:
  vigour:                 # a few demonstrators swing harder (the real test set has some)
    share: 0.05
    LShoulderRoll: {sine: 22, offset: -6}
    LElbowRoll: {scale: 0.25}
