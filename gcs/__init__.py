"""MAVLink vehicle endpoint fed by the running simulation (the only package importing pymavlink)."""
