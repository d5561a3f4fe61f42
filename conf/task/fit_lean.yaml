# Measure a CNN detector's centre lean by crater size and sun on the `split` dataset's places (labelled synthetic
# places; never the held-out band) and save it as its lean calibration (trn.eval.lean.LeanCalibration), which the
# Monte Carlo subtracts at its map's sun when the detector names the file (detector.lean).
_target_: trn.tasks.fit_lean.run
_partial_: true
output: ${paths.root_dir}/models/unetpp_moon_cpu/lean.json
split: train
sun_azimuths_deg: [30.0, 75.0, 120.0, 165.0, 210.0, 255.0, 300.0, 345.0]  # at the map's elevation; 120: the Monte Carlo's
min_diameter_px: ${filter.min_diameter_px}  # the craters the navigation filter predicts
gate_px: 3.0   # pairs within this (wider than the score's tau: a correction can bring a pair inside it)
tau_px: 2.0    # the score's rule, for the before / after check
min_pairs: 20  # a (radius bin, sun) cell with fewer pairs is not corrected (its mean is noise)
publish_dir: null
publish: null
