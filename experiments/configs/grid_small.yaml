# A small grid (6 trials, well under a minute on 2 cores): learning rate x batch size for the
# class-specific dance VAE of the paper's Table I, where the configs differ (a batch of 5 learns
# less per demonstration, a small learning rate learns slowly), so the ranking shows something.
#   pepper-imitate grid experiments/configs/grid_small.yaml --out runs/grid_small
data: null                # null: the shared ICDL 2022 dataset (../shared or $PEPPER_IMITATION_SHARED)
level: medium             # robustness level that ranks the configs
seeds: [0]
base:
  strategy: class-specific
  classes: [dance]
grid:
  train.lr: [3.0e-4, 1.0e-3, 3.0e-3]
  train.batch_size: [1, 5]
