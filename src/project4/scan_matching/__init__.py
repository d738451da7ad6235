"""project4.scan_matching."""
