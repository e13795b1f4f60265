"""JSBSim data of the project, laid out as a JSBSim root directory.

``ROOT`` is the directory to hand to :class:`jsbsim.FGFDMExec`::

    import jsbsim, aircraft
    fdm = jsbsim.FGFDMExec(str(aircraft.ROOT))
    fdm.load_model("afcuas")
"""

from pathlib import Path

ROOT: Path = Path(__file__).resolve().parent
"""JSBSim root directory (contains ``aircraft/``-style model folders, ``engine/``, ``scripts/``)."""
