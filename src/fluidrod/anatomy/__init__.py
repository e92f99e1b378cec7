"""The target: cochlear walls, parametric and published models (:mod:`.cochlea`) and the
fit of segmented wall points (:mod:`.wallfit`). Lengths in mm."""
