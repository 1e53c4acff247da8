"""Source shapes and training pairs. Pure functions here; the Ray fan-out sits on top."""
