"""project4.control."""
