# Both arms raised from hanging to straight up over the head, and held there (a touchdown).
label: touchdown
description: both arms raised straight up and held
time_shift: 0.06  # a person's timing varies from take to take (0: a metronome-exact person, see the spec reference)
joints:
  LShoulderRoll: {keyframes: [[0, 10], [0.35, 170], [1, 170]], offset: [-6, 6], scale: [0.9, 1.05]}
  LElbowRoll: {keyframes: [[0, -5], [1, -5]], offset: [-4, 4], sine: {amplitude: [0.5, 5], periods: 1.5}}
  RShoulderRoll: {keyframes: [[0, -10], [0.35, -170], [1, -170]], offset: [-6, 6], scale: [0.9, 1.05]}
  RElbowRoll: {keyframes: [[0, 5], [1, 5]], offset: [-4, 4], sine: {amplitude: [0.5, 5], periods: 1.5}}
