"""Physical models stepped in lockstep with JSBSim (numpy/scipy only, SI units, no clock)."""
