"""Applications built on the library: the paper's evaluation (:mod:`.evaluation`), benchmarks
(:mod:`.bench`), figures (:mod:`.plots`), Meshcat views (:mod:`.viz`, :mod:`.demos`), the scenario
files' loader (:mod:`.scenario`), sweeps on Dask (:mod:`.sweep`) and the command line
(:mod:`.cli`). The library (``gaussqp.*`` outside this package) never imports from here.
"""
