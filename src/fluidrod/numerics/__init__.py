"""Numerics under the model: planar curves and their distances (:mod:`.curves`) and the
inner loops of the rod's quadrature and the wall distance (:mod:`.kernels`)."""
