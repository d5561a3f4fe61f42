# @package _global_
# Optuna (TPE) search over the filter's tuning, minimising the Monte Carlo's steady-state error:
#   python -m trn.run -m +experiment=mc_5km measurement=simulated +hparams_search=mc_filter_optuna
defaults:
  - override /hydra/sweeper: optuna

objective: steady_pos_mean_m

hydra:
  sweeper:
    direction: minimize
    study_name: mc_filter
    storage: null
    n_trials: 12
    n_jobs: 1
    sampler:
      seed: 0
    params:
      filter.r_scale: interval(0.5, 4.0)
      filter.sigma_acc: tag(log, interval(1e-6, 1e-2))  # the truth has no process noise: 1e-5 is consistent
      matcher.tight_px: choice(3.0, 4.0, 6.0)
