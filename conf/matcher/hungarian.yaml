# Linear assignment on position + apparent diameter; relaxed for the first frames, then tight;
# common-translation consensus check (the paper's mc_5km association).
_target_: trn.match.HungarianMatcher
relaxed_px: 30.0
tight_px: 4.0
relaxed_frames: 10
diameter_weight: 0.25
max_diameter_ratio: 1.6
consensus_px: 2.5
min_votes: 3
