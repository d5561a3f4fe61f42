# detector=cnn_moon with a second look at each peak (trn.detect.verify): peaks from heat 0.12 up are candidates, and
# a classifier on the maps around each (its heat, radius and the rim probabilities along circles about it) keeps
# those whose p(crater >= 10 px) / p(no crater) >= min_ratio. Fitted by `+experiment=fit_verifier`; min_ratio chosen
# on 100 places outside the band under four suns (models/unetpp_moon_cpu/MODEL_CARD.md).
defaults:
  - cnn_moon
  - _self_

center_threshold: 0.12
verifier:
  path: ${paths.root_dir}/models/unetpp_moon_cpu/verifier.pt
  min_ratio: 0.7
