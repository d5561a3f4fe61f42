# The paper's quadrant spread: four anchors at 25% from the edges, nearest unique detection each,
# accepted within tau px of a projected catalog crater. The guards below are off in the paper's form.
_target_: trn.match.QuadrantMatcher
tau_px: 3.0
margin: 0.25
width: ${camera.width}
height: ${camera.height}
relaxed_px: null       # e.g. 15: pre-align predictions by the dominant offset within 15 px ...
relaxed_frames: 0      # ... during the first N frames
consensus_px: null     # e.g. 2.5: drop a fix whose offset disagrees with the others'
min_votes: 3
walk: false            # true: each anchor takes the nearest detection that has a catalog crater within tau
