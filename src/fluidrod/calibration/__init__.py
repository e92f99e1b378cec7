"""The silicone: hyperelastic laws fitted to test data (:mod:`.hyperelastic`) and the
test-cylinder FEM that gives the rod model's effective modulus ``E(p)`` (:mod:`.fem`).
Lengths in mm, stresses and moduli in MPa."""
