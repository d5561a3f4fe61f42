"""The crater detector: a U-Net++ predicting rim and center masks (``model``), its training data
(``datasets``), and the step from probability maps to crater ellipses (``extract``)."""
