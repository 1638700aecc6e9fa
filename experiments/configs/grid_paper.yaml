# The paper's hyperparameter grid (section VI-A): latent size, transformer layers and heads (VAE
# parameters), optimiser, batch size 1-10 and repetitions per presented batch (learning parameters),
# for the class-specific dance VAE (Table I, Fig. 4) and for the multi-class VAE with generative replay
# (Fig. 6), three seeds each: 2 x 1728 configs x 3 seeds = 10368 trials. Meant for a Ray cluster:
#   pepper-imitate grid experiments/configs/grid_paper.yaml --backend ray --address auto --out runs/grid_paper
# The paper does not list its grid's values; these bracket its reported optimum (1 layer, 4 heads,
# latent 12 / 16, Adam, batch 1, 5 / 10 repetitions).
data: null
level: medium
seeds: [0, 1, 2]
base:
  classes: [dance]
grid:
  - strategy: [class-specific]
    model.latent_dim: [4, 8, 12, 16, 24, 32]
    model.layers: [1, 2]
    model.heads: [2, 4, 8]
    train.optimizer: [adam, sgd, adabelief]
    train.batch_size: [1, 2, 5, 10]
    train.repetitions: [1, 5, 10, 20]
  - strategy: [replay-continuous]
    classes: [[dance, fly, wave]]
    model.latent_dim: [4, 8, 12, 16, 24, 32]
    model.layers: [1, 2]
    model.heads: [2, 4, 8]
    train.optimizer: [adam, sgd, adabelief]
    train.batch_size: [1, 2, 5, 10]
    train.repetitions: [1, 5, 10, 20]
