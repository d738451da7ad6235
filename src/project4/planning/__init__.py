"""project4.planning."""
