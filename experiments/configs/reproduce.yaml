# The paper's experiments for `pepper-imitate reproduce`: each one varies a single axis over the
# paper's final setting (1 layer, 4 heads, Adam, batch 1; latent 12 and 5 repetitions for the
# class-specific VAEs, latent 16 and 10 repetitions for the multi-class one: the learner's defaults).
# Every value runs once per seed; trials shared by two experiments run once.
level: medium             # robustness level of the tables (Table I does not name one; medium is the paper's replay filter's)
demos: null               # training demonstrations per class (null: all 20 of the dataset)
experiments:
  table1:                 # Table I: dance, class-specific, batch size 1 vs 5
    base: {strategy: class-specific, classes: [dance]}
    grid: {train.batch_size: [1, 5]}
  fig4_optimizer:         # Fig. 4 left: optimisers, dance, class-specific
    base: {strategy: class-specific, classes: [dance]}
    grid: {train.optimizer: [adam, sgd, adabelief]}
  fig4_latent:            # Fig. 4 right: latent sizes, dance, class-specific
    base: {strategy: class-specific, classes: [dance]}
    grid: {model.latent_dim: [2, 4, 8, 12, 16, 32, 64]}
  fig5:                   # Fig. 5: one class-specific VAE per class
    base: {strategy: class-specific}
    grid: {classes: [[dance], [fly], [wave]]}
  fig6:                   # Fig. 6: one multi-class VAE, the classes in sequence
    base: {classes: [dance, fly, wave]}
    grid: {strategy: [naive, replay-continuous, replay-after]}
