"""The carrier: its geometry (:mod:`.geometry`), material (:mod:`.material`), the rod model
of its shape under pressure (:mod:`.rod`) and a design (:mod:`.design`). Lengths in mm,
pressures and moduli in MPa."""
