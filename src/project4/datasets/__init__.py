"""project4.datasets."""
