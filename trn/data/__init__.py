"""Inputs and training data: crater catalogs, lunar map sources, labels, and the dataset folders."""
