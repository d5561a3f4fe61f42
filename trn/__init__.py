"""trn: deep-learning lunar crater Terrain Relative Navigation.

Stages of the data flow each have a package: ``trn.geo`` (frames, cameras), ``trn.data`` (maps, catalogs,
datasets), ``trn.world`` (synthetic Moon), ``trn.detect`` (U-Net++ detector), ``trn.match``,
``trn.nav`` (EKF), ``trn.sim`` / ``trn.eval`` (Monte Carlo, characterization) and ``trn.tracking`` (MLflow).
``python -m trn.run`` is the single entry point; ``trn.tasks`` holds what it can run.
"""

from pathlib import Path

__version__ = "0.1.0"

#: The repository root: the folder holding ``conf/`` (trn is installed editable from its monorepo).
REPO_ROOT = Path(__file__).resolve().parent.parent
