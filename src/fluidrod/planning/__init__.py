"""The insertion: where the stylet clamps the carrier (:mod:`.stylet`), the pressure plan
of each step (:mod:`.insertion`), the forces where the carrier touches (:mod:`.contact`)
and how likely a plan stays clear under the lab's tolerances (:mod:`.uncertainty`)."""
