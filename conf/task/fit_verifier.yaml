# Fit a centernet CNN detector's candidate verifier (trn.detect.verify) on the `split` dataset's frames (labelled
# synthetic places; never the held-out band or real images). The verifier is chosen into a detector with
# detector.verifier.path / min_ratio (conf/detector/cnn_moon_verified.yaml).
_target_: trn.tasks.fit_verifier.run
_partial_: true
output: ${paths.root_dir}/models/unetpp_moon_cpu/verifier.pt
split: train
candidate_threshold: 0.12  # the heat the candidates are drawn from (a verified detector draws its own from >= this)
tau_px: 2.0                # a candidate is a crater's when within this of its centre (the scorer's rule)
min_diameter_px: 10.0      # the craters worth keeping: the scored size (smaller ones count for nothing either way)
val_fraction: 0.2          # frames held out to report the loss and what each min_ratio keeps
hidden: 32
epochs: 60
lr: 3.0e-3
weight_decay: 1.0e-4
seed: 0
min_ratios: [0.3, 0.5, 0.7, 1.0]
publish_dir: null
publish: null
