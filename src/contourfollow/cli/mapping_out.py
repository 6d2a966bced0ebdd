"""``--map-out DIR`` of ``run`` and ``navigate``: placeholder until the map of a run is built."""
