"""Data association (config group `matcher`): detections <-> catalog craters projected from the predicted
state. One interface, ``matcher.match(detections, predicted, k) -> Matches``, where both tables have
pixel columns x, y and a (semi-major axis, NaN when unknown) and k is the frame number (thresholds may
relax for the first frames)."""

from trn.match.base import Matches
from trn.match.hungarian import HungarianMatcher
from trn.match.quadrant import QuadrantMatcher

__all__ = ["HungarianMatcher", "Matches", "QuadrantMatcher"]
