"""Layer 6, calibration studies: the calibration share of var(Z) and one rig's systematic error."""
