"""The learner: label-conditioned transformer VAE, losses, online trainer, incremental strategies."""
