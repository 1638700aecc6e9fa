# A small grid (8 trials, about a minute on 2 cores): latent size x optimiser for the class-specific
# dance VAE of the paper's Table I, two seeds each.
#   pepper-imitate grid experiments/configs/grid_small.yaml --out runs/grid_small
data: null                # null: the shared ICDL 2022 dataset (../shared or $PEPPER_IMITATION_SHARED)
level: medium             # robustness level that ranks the configs
seeds: [0, 1]
base:
  strategy: class-specific
  classes: [dance]
grid:
  model.latent_dim: [8, 12]
  train.optimizer: [adam, adabelief]
