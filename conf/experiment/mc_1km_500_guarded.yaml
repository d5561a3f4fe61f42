# @package _global_
# trn's variant of the paper's 1 km Monte Carlo (`+experiment=mc_1km_500`): the same descent, errors and
# filter, with the quadrant spread's guards on -- a pre-shift by the dominant offset within 15 px for the
# first 10 frames, each anchor walking to the nearest detection with a catalog crater in reach, and a
# consensus check on the fixes. The bare form loses lock in some trials in the first frames; this one is
# what trn recommends.
defaults:
  - mc_1km_500
  # On the default world and detector (world=moonlike, detector=cnn_moon) since session 30; until then the
  # synthetic Moon's (`world=synthetic detector=cnn_int8 task.realizations=500` reruns that form).
  - _self_

name: mc_1km_500_guarded

task:
  # The bare form's 50 truths (10 initial errors each), whose frames it has rendered and detected already: a
  # truth per trial (issue 17's independent realizations, task.realizations=500) is 250,000 frames of the default
  # world's camera and detector, ~5 h on 2 cores. On world=synthetic it ran 500 (until session 30).
  realizations: 50
  publish_dir: ${paths.root_dir}/experiments/mc_1km_500_guarded

matcher:
  relaxed_px: 15.0
  relaxed_frames: 10
  # A fix is kept when its offset is within this of the frame's median offset: 1.5 px is ~3 sigma of a right
  # pair's deviation (the detector's per-crater error along these frames, bias + white, 0.43 px per axis: about
  # 0.5 px per axis from a median of four). 2.5 px (until 2026-12-17) let 1.8 % of the fixes be wrong matches,
  # and the trial-frames after one held the filter's NEES excess (experiments/mc_1km_500_guarded/README.md).
  consensus_px: 1.5
  walk: true

filter:
  # trn's error model (as mc_5km): crater and common-offset states fitted along these truths' frames, where the
  # paper's form inflates a white R by 2.
  r_scale: 1.0
  crater_bias_sigma_px: auto
  crater_drift_sigma_pxps: auto
  crater_white_sigma_px: auto
  common_offset_sigma_px: auto
  common_bias_sigma_px: auto
  common_bias_time_s: auto
  common_drift_sigma_pxps: auto
  # The camera's scale error (task.intrinsics_error) as a state: with no altimeter the pinhole descent reads a
  # focal-length error as altitude. On its first 100 truths with the simulated detector (white errors, the truth's
  # attitude, catalog and camera errors kept; session 18) NEES in band 0.618 -> 0.942, radial NEES 1.25 -> 1.14;
  # mc_5km (orthographic, altimeter) showed no change with it in CNN mode, so it stays off there.
  scale_state: true
  # One or two fixes in a frame are used only while the prediction's own 3-sigma in the image lies within the
  # matcher's reach (tau, 3 px): wider, a wrong crater in reach can be nearer than the right one, and no consensus
  # check runs on fewer than three. Session 19's lost trial 137 (3.6 km off at the start, 2.6 px of 1-sigma) took
  # wrong lone fixes from frame 0 and later collapsed a 7 km 3-sigma to 0.65 km, 7 km from the truth; a limit of
  # tau itself (1-sigma 3 px) refused the late ones only (session 20: trial 137's NEES 3,595 -> 426).
  few_fix_sigma_px: 1.0
  # A trial that has used no fix for 10 frames in a row hands the matcher a fresh start (its pre-shift by the
  # dominant offset) until one is used: session 20's lost trials 5 and 135 began 3-4 km off (beyond the 10
  # pre-shift frames' reach) and never used a fix; with this they end 102 m and 38 m off (replayed alone).
  reacquire_frames: 10
