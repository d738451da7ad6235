"""Monte Carlo localization (AMCL): motion and sensor models, KLD-sampling, resampling, clustering."""
