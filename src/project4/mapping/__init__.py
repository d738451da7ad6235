"""project4.mapping."""
