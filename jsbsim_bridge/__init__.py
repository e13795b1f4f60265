"""The only package that imports jsbsim.

It loads the aircraft, binds JSBSim properties once, converts units at the boundary,
steps JSBSim and the ``systems`` models in one fixed-dt loop, flies maneuvers, records
histories, runs studies and provides the ``afcsim`` command line.
"""

from jsbsim_bridge.errors import AfcsimError

__all__ = ["AfcsimError"]
