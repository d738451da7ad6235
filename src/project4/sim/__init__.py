"""project4.sim."""
