"""``make bench`` / ``python -m trn.bench [SECTION ...]``: each section measures trn beside a baseline in
the same run and prints the ratio, so numbers from different machines are never compared raw.

Sections are added by the stages as they land (patch rendering, detector, EKF, ...)."""
