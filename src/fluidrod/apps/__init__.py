"""What a user runs: the command line (:mod:`.cli`), the paper's report, plots,
experiments (templates, measurements) and virtual trials. The only layer that draws
(matplotlib) or parses a command line."""
