"""Making a carrier for a target: the synthesis of its outer radius (:mod:`.synthesis`)
and the design for insertability that chooses its offset (:mod:`.designer`)."""
